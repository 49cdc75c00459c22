# The trainer: one per deployment; it learns from the collector's EpisodeRecords and publishes
# PolicyUpdates (transient-local, so workers that start later get the newest version).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mnemo-trainer
  namespace: mnemo
  labels: {app.kubernetes.io/name: mnemo, app.kubernetes.io/component: trainer}
spec:
  replicas: 1
  strategy: {type: Recreate}
  selector:
    matchLabels: {app.kubernetes.io/name: mnemo, app.kubernetes.io/component: trainer}
  template:
    metadata:
      labels: {app.kubernetes.io/name: mnemo, app.kubernetes.io/component: trainer}
    spec:
      containers:
        - name: trainer
          image: registry.example.com/mnemo:0.1.0
          imagePullPolicy: IfNotPresent
          command: ["/usr/lib/mnemo/trainer", "-c", "/usr/share/mnemo/config/trainer.pbtxt",
                    "--set", "service.health_file=/run/mnemo/trainer.health",
                    "--set", "service.dds.participant_profile=mnemo.participant.network"]
          env:
            - {name: ROS_DISCOVERY_SERVER, value: "mnemo-discovery.mnemo.svc.cluster.local:11811"}
          # Probes read the health file the service rewrites with each health sample
          # (service.health_file): ready while RUNNING, alive while the file is fresh.
          readinessProbe:
            exec: {command: ["/bin/sh", "-c", "grep -q '^SERVICE_RUNNING ' /run/mnemo/trainer.health"]}
            periodSeconds: 5
          livenessProbe:
            exec: {command: ["/bin/sh", "-c", "test $(( $(date +%s) - $(cut -d' ' -f2 /run/mnemo/trainer.health) )) -lt 30"]}
            initialDelaySeconds: 30
            periodSeconds: 10
          securityContext: &restricted
            runAsNonRoot: true
            runAsUser: 65532
            runAsGroup: 65532
            readOnlyRootFilesystem: true
            allowPrivilegeEscalation: false
            capabilities: {drop: ["ALL"]}
          volumeMounts:
            - {name: run, mountPath: /run/mnemo}
          resources:
            requests: {cpu: 500m, memory: 256Mi}
            limits: {memory: 2Gi}
      terminationGracePeriodSeconds: 15
      volumes:
        - name: run
          emptyDir: {medium: Memory, sizeLimit: 1Mi}

# The feedback collector: one per deployment (its SQLite database must have one writer), on a
# persistent volume so that a restarted pod keeps every acknowledged episode.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: mnemo-feedback-db
  namespace: mnemo
spec:
  accessModes: ["ReadWriteOnce"]
  resources:
    requests: {storage: 10Gi}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mnemo-feedback
  namespace: mnemo
  labels: {app.kubernetes.io/name: mnemo, app.kubernetes.io/component: feedback}
spec:
  replicas: 1
  strategy: {type: Recreate}  # never two writers on one database
  selector:
    matchLabels: {app.kubernetes.io/name: mnemo, app.kubernetes.io/component: feedback}
  template:
    metadata:
      labels: {app.kubernetes.io/name: mnemo, app.kubernetes.io/component: feedback}
    spec:
      containers:
        - name: feedback
          image: registry.example.com/mnemo:0.1.0
          imagePullPolicy: IfNotPresent
          command: ["/usr/lib/mnemo/feedback", "-c", "/usr/share/mnemo/config/feedback.pbtxt",
                    "--set", "database=/var/lib/mnemo/feedback.db",
                    "--set", "service.health_file=/run/mnemo/feedback.health",
                    "--set", "service.dds.participant_profile=mnemo.participant.network"]
          env:
            - {name: ROS_DISCOVERY_SERVER, value: "mnemo-discovery.mnemo.svc.cluster.local:11811"}
          # Probes read the health file the service rewrites with each health sample
          # (service.health_file): ready while RUNNING, alive while the file is fresh.
          readinessProbe:
            exec: {command: ["/bin/sh", "-c", "grep -q '^SERVICE_RUNNING ' /run/mnemo/feedback.health"]}
            periodSeconds: 5
          livenessProbe:
            exec: {command: ["/bin/sh", "-c", "test $(( $(date +%s) - $(cut -d' ' -f2 /run/mnemo/feedback.health) )) -lt 30"]}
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
            - {name: db, mountPath: /var/lib/mnemo}
            - {name: run, mountPath: /run/mnemo}
          resources:
            requests: {cpu: "1", memory: 256Mi}
            limits: {memory: 1Gi}
      terminationGracePeriodSeconds: 15  # SIGTERM stores what is finished and exits (deploy_test)
      securityContext: {fsGroup: 65532}  # the volume writable by the non-root user
      volumes:
        - name: db
          persistentVolumeClaim: {claimName: mnemo-feedback-db}
        - name: run
          emptyDir: {medium: Memory, sizeLimit: 1Mi}

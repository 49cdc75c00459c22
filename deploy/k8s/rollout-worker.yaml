# Rollout workers: one simulated robot per pod (camera_source), with its own memory and planner in
# the same pod, which serve only that robot (`robots`: the pod's name) although every pod shares
# the domain (`mnemo bench scale --deployment per-worker` measures this layout). The three share the pod's /dev/shm (an in-memory emptyDir), so raw frames go by
# data-sharing and stay in the pod: the frames partition is the pod's hostname. The robot id is
# the pod's name. Scale with the replica count: `kubectl -n mnemo scale deployment
# mnemo-rollout-worker --replicas=N` (docs/operations/scaling.md: measured cost per worker).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mnemo-rollout-worker
  namespace: mnemo
  labels: {app.kubernetes.io/name: mnemo, app.kubernetes.io/component: rollout-worker}
spec:
  replicas: 4  # the worker count
  selector:
    matchLabels: {app.kubernetes.io/name: mnemo, app.kubernetes.io/component: rollout-worker}
  template:
    metadata:
      labels: {app.kubernetes.io/name: mnemo, app.kubernetes.io/component: rollout-worker}
    spec:
      containers:
        - name: camera-source
          image: registry.example.com/mnemo:0.1.0
          imagePullPolicy: IfNotPresent
          command: ["/bin/sh", "-c", "exec /usr/lib/mnemo/camera_source -c /usr/share/mnemo/config/camera_source.pbtxt --set robot_id=$(POD_NAME) --set service.instance=$(POD_NAME) --set service.health_file=/run/mnemo/camera_source.health --set service.dds.participant_profile=mnemo.participant.network"]
          env: &worker_env
            - name: POD_NAME
              valueFrom: {fieldRef: {fieldPath: metadata.name}}
            - {name: ROS_DISCOVERY_SERVER, value: "mnemo-discovery.mnemo.svc.cluster.local:11811"}
          volumeMounts: &mounts
            - {name: shm, mountPath: /dev/shm}
            - {name: run, mountPath: /run/mnemo}
          # Probes read the health file the service rewrites with each health sample
          # (service.health_file): ready while RUNNING, alive while the file is fresh.
          readinessProbe:
            exec: {command: ["/bin/sh", "-c", "grep -q '^SERVICE_RUNNING ' /run/mnemo/camera_source.health"]}
            periodSeconds: 5
          livenessProbe:
            exec: {command: ["/bin/sh", "-c", "test $(( $(date +%s) - $(cut -d' ' -f2 /run/mnemo/camera_source.health) )) -lt 30"]}
            initialDelaySeconds: 30
            periodSeconds: 10
          securityContext: &restricted
            runAsNonRoot: true
            runAsUser: 65532
            runAsGroup: 65532
            readOnlyRootFilesystem: true
            allowPrivilegeEscalation: false
            capabilities: {drop: ["ALL"]}
          resources:  # measured: about 0.6-0.9 cores and 70 MiB per simulated robot (bench scale)
            requests: {cpu: 700m, memory: 128Mi}
            limits: {memory: 512Mi}
        - name: memory
          image: registry.example.com/mnemo:0.1.0
          imagePullPolicy: IfNotPresent
          command: ["/bin/sh", "-c", "exec /usr/lib/mnemo/memory -c /usr/share/mnemo/config/memory.pbtxt --set robots=$(POD_NAME) --set service.instance=$(POD_NAME) --set service.health_file=/run/mnemo/memory.health --set service.dds.participant_profile=mnemo.participant.network"]
          env: *worker_env
          volumeMounts: *mounts
          readinessProbe:
            exec: {command: ["/bin/sh", "-c", "grep -q '^SERVICE_RUNNING ' /run/mnemo/memory.health"]}
            periodSeconds: 5
          livenessProbe:
            exec: {command: ["/bin/sh", "-c", "test $(( $(date +%s) - $(cut -d' ' -f2 /run/mnemo/memory.health) )) -lt 30"]}
            initialDelaySeconds: 30
            periodSeconds: 10
          securityContext: *restricted
          resources:
            requests: {cpu: 200m, memory: 128Mi}
            limits: {memory: 512Mi}
        - name: planner
          image: registry.example.com/mnemo:0.1.0
          imagePullPolicy: IfNotPresent
          command: ["/bin/sh", "-c", "exec /usr/lib/mnemo/planner -c /usr/share/mnemo/config/planner.pbtxt --set likelihood=learned --set robots=$(POD_NAME) --set service.instance=$(POD_NAME) --set service.health_file=/run/mnemo/planner.health --set service.dds.participant_profile=mnemo.participant.network"]
          env: *worker_env
          volumeMounts: *mounts
          readinessProbe:
            exec: {command: ["/bin/sh", "-c", "grep -q '^SERVICE_RUNNING ' /run/mnemo/planner.health"]}
            periodSeconds: 5
          livenessProbe:
            exec: {command: ["/bin/sh", "-c", "test $(( $(date +%s) - $(cut -d' ' -f2 /run/mnemo/planner.health) )) -lt 30"]}
            initialDelaySeconds: 30
            periodSeconds: 10
          securityContext: *restricted
          resources:
            requests: {cpu: 400m, memory: 64Mi}
            limits: {memory: 512Mi}
      terminationGracePeriodSeconds: 15
      volumes:
        - name: shm
          emptyDir: {medium: Memory, sizeLimit: 512Mi}
        - name: run
          emptyDir: {medium: Memory, sizeLimit: 1Mi}

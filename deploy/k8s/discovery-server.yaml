# The Fast DDS discovery server every mnemo process is a client of (ROS_DISCOVERY_SERVER): with it,
# each participant talks to one server instead of multicasting to every other one, so discovery
# traffic grows with the number of processes, not with its square.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mnemo-discovery
  namespace: mnemo
  labels: {app.kubernetes.io/name: mnemo, app.kubernetes.io/component: discovery}
spec:
  replicas: 1
  selector:
    matchLabels: {app.kubernetes.io/name: mnemo, app.kubernetes.io/component: discovery}
  template:
    metadata:
      labels: {app.kubernetes.io/name: mnemo, app.kubernetes.io/component: discovery}
    spec:
      containers:
        - name: discovery
          image: registry.example.com/mnemo:0.1.0
          imagePullPolicy: IfNotPresent
          # The server binary itself, not the `fastdds discovery` wrapper: the wrapper is a Python
          # script that, as PID 1, ignores SIGTERM and, killed, leaves its server running.
          command: ["/usr/bin/fast-discovery-server", "-i", "0", "-l", "0.0.0.0", "-p", "11811"]
          # No health file: alive while its UDP port is bound (a probe of UDP needs a client).
          securityContext:
            runAsNonRoot: true
            runAsUser: 65532
            runAsGroup: 65532
            readOnlyRootFilesystem: true
            allowPrivilegeEscalation: false
            capabilities: {drop: ["ALL"]}
          ports:
            - {name: discovery, containerPort: 11811, protocol: UDP}
          resources:
            requests: {cpu: 250m, memory: 128Mi}
            limits: {memory: 512Mi}
      # PID 1 of the container would be the server; the pod's pause process takes that role, so
      # SIGTERM reaches the server with its default action (stop) even if it installs no handler.
      shareProcessNamespace: true
      terminationGracePeriodSeconds: 15
---
apiVersion: v1
kind: Service
metadata:
  name: mnemo-discovery
  namespace: mnemo
  labels: {app.kubernetes.io/name: mnemo, app.kubernetes.io/component: discovery}
spec:
  selector: {app.kubernetes.io/name: mnemo, app.kubernetes.io/component: discovery}
  ports:
    - {name: discovery, port: 11811, targetPort: 11811, protocol: UDP}

apiVersion: v1
kind: Namespace
metadata:
  name: mnemo
  labels: {app.kubernetes.io/name: mnemo}

# The image deploy/k8s/*.yaml run (`mnemo:latest`): this tree built on Debian 12 at /opt/mnemo,
# every service and the `fastdds` tool (the discovery server) on it.
#   docker build -f deploy/k8s/Dockerfile -t mnemo:latest .
# Not built by the test suite (this machine has no container runtime); the manifests it serves are
# validated there (tests/system/deploy_test.cc).
FROM debian:12
COPY . /opt/mnemo
WORKDIR /opt/mnemo
RUN apt-get update && apt-get install -y --no-install-recommends nodejs npm \
 && tools/install-deps && tools/build \
 && rm -rf /var/lib/apt/lists/* /root/.npm
ENV PATH=/opt/mnemo/build/tools:$PATH

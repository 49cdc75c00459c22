// Test-only: validates Kubernetes manifests against the API's JSON schemas (kubernetes-models,
// generated from the Kubernetes OpenAPI spec; not mnemo's code) and checks that the files make
// the deployment docs/operations/scaling.md describes. Usage: node validate.mjs FILE.yaml... ;
// prints one JSON line, exits 1 naming the file, document and field on the first invalid one.
import { readFileSync } from "node:fs";
import { parseAllDocuments } from "yaml";
import * as apps from "kubernetes-models/apps/v1";
import * as core from "kubernetes-models/v1";

const kinds = {
  "apps/v1/Deployment": apps.Deployment,
  "v1/Service": core.Service,
  "v1/PersistentVolumeClaim": core.PersistentVolumeClaim,
  "v1/Namespace": core.Namespace,
  "v1/ConfigMap": core.ConfigMap,
};
const objects = [];
for (const file of process.argv.slice(2)) {
  const docs = parseAllDocuments(readFileSync(file, "utf8"));
  docs.forEach((doc, i) => {
    if (doc.errors.length) {
      console.error(`${file}: document ${i + 1}: YAML: ${doc.errors[0].message}`);
      process.exit(1);
    }
    const obj = doc.toJS();
    if (obj === null) return;
    const Kind = kinds[`${obj.apiVersion}/${obj.kind}`];
    if (!Kind) {
      console.error(`${file}: document ${i + 1}: no schema here for ${obj.apiVersion} ${obj.kind}`);
      process.exit(1);
    }
    try {
      new Kind(obj).validate();
    } catch (e) {
      console.error(`${file}: document ${i + 1} (${obj.kind} ${obj.metadata?.name}): ${e.message}`);
      process.exit(1);
    }
    objects.push({ file, obj });
  });
}
const summary = objects.map(({ file, obj }) => ({
  file: file.split("/").pop(),
  kind: obj.kind,
  name: obj.metadata?.name,
  replicas: obj.spec?.replicas,
  containers: obj.spec?.template?.spec?.containers?.map((c) => c.name),
  ports: obj.spec?.ports?.map((p) => `${p.port}/${p.protocol}`),
  // What a test runs and checks of each container: its command, plain env values, probes' exec
  // commands and security context, and the pod's grace period (the YAML's anchors resolved).
  pod: obj.spec?.template?.spec && {
    terminationGracePeriodSeconds: obj.spec.template.spec.terminationGracePeriodSeconds ?? 30,
    shareProcessNamespace: obj.spec.template.spec.shareProcessNamespace ?? false,
    containers: obj.spec.template.spec.containers.map((c) => ({
      name: c.name,
      command: c.command ?? [],
      env: Object.fromEntries((c.env ?? []).filter((e) => e.value !== undefined).map((e) => [e.name, e.value])),
      readiness: c.readinessProbe?.exec?.command ?? null,
      liveness: c.livenessProbe?.exec?.command ?? null,
      securityContext: c.securityContext ?? null,
    })),
  },
}));
console.log(JSON.stringify({ valid: true, objects: summary }));

# A Kubernetes Indexed Job running one rangenav batch in 8 shards (docs/batch.md).
#   kubectl apply -f docs/examples/batch-k8s-indexed-job.yaml
# Each pod gets JOB_COMPLETION_INDEX (0..7) from Kubernetes; --shards 8 must equal completions.
# A pod that is retried resumes (--resume): inputs whose outputs verify are skipped.
# Afterwards (e.g. from a pod with the same volume):
#   rangenav merge-manifests /data/out/*.json -o /data/out-all.json
apiVersion: batch/v1
kind: Job
metadata:
  name: rangenav-batch
spec:
  completionMode: Indexed
  completions: 8          # = --shards
  parallelism: 8
  backoffLimit: 16        # retries over all indices (exit status 1 = some input failed, see the manifest)
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: rangenav
          image: registry.example.org/rangenav:latest
          command:
            - rangenav
            - batch
            - /config/range-planes.yaml
            - --inputs
            - /data/scans/*.range   # no shell here: rangenav expands the glob itself, sorted
            - --out
            - /data/out
            - -j
            - "2"
            - --shards
            - "8"
            - --resume
          resources:
            requests: {cpu: "2", memory: 2Gi}
            limits: {cpu: "2", memory: 4Gi}
          volumeMounts:
            - {name: data, mountPath: /data}
            - {name: config, mountPath: /config, readOnly: true}
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: rangenav-scans   # ReadWriteMany: every pod writes into /data/out
        - name: config
          configMap:
            name: rangenav-pipeline     # kubectl create configmap rangenav-pipeline --from-file=configs/pipelines/range-planes.yaml

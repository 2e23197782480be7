# A skyrelay sweep as a Kubernetes Indexed Job: pod I of K runs shard I/K (0-based, the
# pod's JOB_COMPLETION_INDEX) into /results/shard-I.jsonl on a shared volume; then
#   kubectl apply -f docs/cluster/sweep-job.yaml
#   kubectl wait --for=condition=complete job/skyrelay-sweep --timeout=4h
#   skyrelay sweep-report results/shard-*.jsonl --svg sweep.svg   (from the volume)
# A retried pod continues its file (--resume). The image is docs/cluster/Dockerfile's.
apiVersion: batch/v1
kind: Job
metadata:
  name: skyrelay-sweep
spec:
  completionMode: Indexed
  completions: 10          # K: keep equal to the K in --shard below
  parallelism: 10
  backoffLimitPerIndex: 3  # Kubernetes >= 1.29; older clusters: backoffLimit
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          image: skyrelay:0.1
          command: ["/bin/sh", "-c"]
          args:
            - >-
              skyrelay sweep /scenarios/relay.toml --runs 10000 --jobs 2
              --vary comms.latency_s=0..0.6/3 --vary comms.loss=0..0.1
              --shard "${JOB_COMPLETION_INDEX}/10"
              --out "/results/shard-${JOB_COMPLETION_INDEX}.jsonl" --resume
          resources:
            requests: {cpu: "2", memory: 256Mi}
            limits: {cpu: "2", memory: 1Gi}
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: skyrelay-results   # ReadWriteMany, created beforehand

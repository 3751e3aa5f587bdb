# A scenario-family sweep as a Kubernetes Indexed Job: pod k runs shard k of `completions`
# (workcell reads JOB_COMPLETION_INDEX, and the count from WORKCELL_SHARDS, which must equal
# `completions`), all into one volume; a pod that is restarted continues its shard
# (--resume). The image holds the workcell binary and the repository's benchmarks/ and
# scenes/ (and WORKCELL_ASSETS pointing at its assets/). When the job is done, run
# `workcell report /results/walk_in` where the volume is mounted.
apiVersion: batch/v1
kind: Job
metadata:
  name: workcell-sweep-walk-in
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: sweep
          image: workcell:latest
          workingDir: /workcell
          command:
            - workcell
            - sweep
            - benchmarks/walk_in.toml
            - --out
            - /results/walk_in
            - --jobs
            - "2"
            - --resume
          env:
            - name: WORKCELL_SHARDS
              value: "4"
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: workcell-results

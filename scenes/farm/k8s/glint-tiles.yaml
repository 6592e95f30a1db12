# A Kubernetes Indexed Job rendering tile $JOB_COMPLETION_INDEX of 8 of a scene to a shared
# volume; glint-merge.yaml then assembles them. The image needs the glint binary and the scene
# (e.g. built from this repository with `cargo build --release`); the claim glint-out is a
# ReadWriteMany volume that every pod mounts at /out.
apiVersion: batch/v1
kind: Job
metadata:
  name: glint-tiles
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: glint
          image: glint:latest
          env:
            # Indexed Jobs set this themselves; declaring it lets $(JOB_COMPLETION_INDEX) expand
            # in the arguments below.
            - name: JOB_COMPLETION_INDEX
              valueFrom:
                fieldRef:
                  fieldPath: metadata.annotations['batch.kubernetes.io/job-completion-index']
          command: ["glint"]
          args: ["render", "/scenes/whitted.toml", "--tile", "auto/8", "--threads", "2",
                 "-o", "/out/tile_$(JOB_COMPLETION_INDEX).exr", "--no-overwrite", "--quiet"]
          resources:
            requests: {cpu: "2", memory: "512Mi"}
          volumeMounts:
            - {name: out, mountPath: /out}
      volumes:
        - name: out
          persistentVolumeClaim: {claimName: glint-out}

# A Kubernetes Indexed Job rendering frame $JOB_COMPLETION_INDEX of the 24 frames of
# scenes/orbit.toml to a shared volume, one pod a frame. The image needs the glint binary and the
# scene; the claim glint-out is a ReadWriteMany volume that every pod mounts at /out.
apiVersion: batch/v1
kind: Job
metadata:
  name: glint-frames
spec:
  completionMode: Indexed
  completions: 24
  parallelism: 8
  backoffLimit: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: glint
          image: glint:latest
          command: ["glint"]
          # --frame auto reads $JOB_COMPLETION_INDEX, which Indexed Jobs set; {frame:04} names
          # the file after it.
          args: ["render", "/scenes/orbit.toml", "--frame", "auto", "--threads", "2",
                 "-o", "/out/frame_{frame:04}.png", "--no-overwrite", "--quiet"]
          resources:
            requests: {cpu: "2", memory: "512Mi"}
          volumeMounts:
            - {name: out, mountPath: /out}
      volumes:
        - name: out
          persistentVolumeClaim: {claimName: glint-out}

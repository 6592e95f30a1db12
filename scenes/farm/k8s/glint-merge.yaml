# Runs after glint-tiles has completed (kubectl wait --for=condition=complete job/glint-tiles):
# assembles the eight tiles into /out/full.exr, failing if any pixel is missing.
apiVersion: batch/v1
kind: Job
metadata:
  name: glint-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: glint:latest
          command: ["sh", "-c", "glint merge $(for i in $(seq 0 7); do echo /out/tile_$i.exr; done) -o /out/full.exr"]
          volumeMounts:
            - {name: out, mountPath: /out}
      volumes:
        - name: out
          persistentVolumeClaim: {claimName: glint-out}

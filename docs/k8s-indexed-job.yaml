# A dronecoil sweep as a Kubernetes Indexed Job: each pod runs one shard. Kubernetes sets the
# 0-based JOB_COMPLETION_INDEX; DRONECOIL_SHARD_COUNT must equal `completions`. Every pod writes
# its shard folder to a shared volume; merge afterwards with
#   dronecoil sweep-merge /runs/mc/shard-* --out /runs/mc/all
# A pod that is rescheduled resumes its shard (`--resume`). Build an image holding the
# `dronecoil` binary and the project's worlds/ and models/ (for example from rust:1.95 with
# `cargo build --profile fast -p dronecoil-cli --no-default-features`).
apiVersion: batch/v1
kind: Job
metadata:
  name: dronecoil-sweep
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          image: registry.example.org/dronecoil:0.1.0
          workingDir: /opt/dronecoil
          env:
            - name: DRONECOIL_SHARD_COUNT
              value: "16"
          command: ["/bin/sh", "-c"]
          args:
            - >-
              dronecoil sweep worlds/quad_hover_pad.toml
              --set 'vehicle.quad.control.position_pole_rad_s=1.0..4.0'
              --set 'vehicle.quad.sensor.noise_std_a=0.0..0.2'
              --set 'seed=1,2,3,4'
              --samples 64 --sample-seed 2026 --resume
              --out /runs/mc/shard-$JOB_COMPLETION_INDEX
          resources:
            requests: { cpu: "2", memory: 1Gi }
          volumeMounts:
            - { name: runs, mountPath: /runs }
      volumes:
        - name: runs
          persistentVolumeClaim: { claimName: dronecoil-runs }

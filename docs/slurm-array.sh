#!/usr/bin/env bash
# A dronecoil sweep as a Slurm array job: each array task runs its shard of the sweep (the
# shard is read from SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT and SLURM_ARRAY_TASK_MIN),
# writing runs/mc/shard-<task>/; a last job that depends on the array merges the shards.
#
#   sbatch docs/slurm-array.sh                                  # submits the array
#   sbatch --dependency=afterok:<array job id> --wrap \
#     'dronecoil sweep-merge runs/mc/shard-* --out runs/mc/all'  # then merges
#
# A task that failed or was pre-empted is resubmitted with the same --array index; `--resume`
# keeps the runs its folder already holds. Every task must see the same world and --set values
# (the shards refuse to merge otherwise). Build once on the cluster:
#   cargo build --profile fast -p dronecoil-cli --no-default-features   # target/fast/dronecoil
#
#SBATCH --job-name=dronecoil-sweep
#SBATCH --array=0-15
#SBATCH --cpus-per-task=2
#SBATCH --time=02:00:00
#SBATCH --output=runs/mc/slurm-%A_%a.out
set -euo pipefail
DRONECOIL=${DRONECOIL:-target/fast/dronecoil}
mkdir -p runs/mc
"$DRONECOIL" sweep worlds/quad_hover_pad.toml \
  --set 'vehicle.quad.control.position_pole_rad_s=1.0..4.0' \
  --set 'vehicle.quad.sensor.noise_std_a=0.0..0.2' \
  --set 'seed=1,2,3,4' \
  --samples 64 --sample-seed 2026 \
  --jobs "${SLURM_CPUS_PER_TASK:-0}" --resume \
  --out "runs/mc/shard-${SLURM_ARRAY_TASK_ID}"

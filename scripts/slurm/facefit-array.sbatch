#!/bin/bash
# One task of a Slurm array over a data set. `facefit batch` reads the task's place in the array
# (SLURM_ARRAY_TASK_ID, _MIN, _MAX, _STEP, _COUNT) and fits every N-th scan of the sorted list
# into the shared --out_dir, skipping the scans a done-record says are done. Arguments after the
# script are facefit batch's:
#
#   jid=$(sbatch --parsable --array=0-39 scripts/slurm/facefit-array.sbatch \
#           --template=T.obj --inputs='scans/*.ply' --out_dir=D)
#   sbatch --dependency=afterany:$jid --wrap="facefit batch --merge --out_dir=D"
#
# Resubmitting the same array redoes only what has no complete outputs (tasks cut at their time
# limit, crashed workers, changed inputs or flags); add --retry_failed to also redo the scans
# recorded as failed. FACEFIT names the executable when it is not on the PATH. README.md, "Batch
# runs and Slurm", says how to size the array.
#SBATCH --job-name=facefit
#SBATCH --cpus-per-task=2
#SBATCH --mem-per-cpu=1G
#SBATCH --time=04:00:00
#SBATCH --output=facefit-%A_%a.out
set -euo pipefail
exec "${FACEFIT:-facefit}" batch "$@"

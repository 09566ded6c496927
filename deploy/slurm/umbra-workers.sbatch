#!/bin/bash
# Starts one umbra-worker on each node of the allocation, against a running coordinator. The
# workers pull tiles until the queue has been empty for --idle-exit seconds, then leave, so the
# allocation ends with the work instead of holding nodes.
#
#   sbatch --nodes=8 deploy/slurm/umbra-workers.sbatch farm.example.com:7878 [TOKEN_FILE]
#
# Environment: UMBRA_WORKER (default: umbra-worker on PATH), UMBRA_IDLE_EXIT (seconds, 60),
# UMBRA_CACHE (default: node-local $TMPDIR or /tmp).
#SBATCH --job-name=umbra-workers
#SBATCH --ntasks-per-node=1
#SBATCH --exclusive
# At the time limit Slurm sends SIGTERM first: each worker stops its tile between rows and hands
# the lease back, so nothing is lost.
#SBATCH --signal=TERM@60
#SBATCH --output=umbra-workers-%j.log
set -euo pipefail
COORDINATOR=${1:?usage: sbatch umbra-workers.sbatch HOST:PORT [TOKEN_FILE]}
TOKEN_FILE=${2:-}
WORKER=${UMBRA_WORKER:-umbra-worker}
IDLE=${UMBRA_IDLE_EXIT:-60}
CACHE_ROOT=${UMBRA_CACHE:-${TMPDIR:-/tmp}}
echo "umbra-workers: job $SLURM_JOB_ID on $SLURM_JOB_NUM_NODES node(s) ($SLURM_JOB_NODELIST) -> $COORDINATOR"
# srun starts one task per node; each worker renders with every CPU Slurm gives the node.
exec srun --kill-on-bad-exit=0 bash -c '
  exec "$0" --coordinator "$1" ${SLURM_CPUS_ON_NODE:+--threads "$SLURM_CPUS_ON_NODE"} \
    --name "$(hostname)" --cache "$2/umbra-cache-$SLURM_JOB_ID" --idle-exit "$3" \
    ${4:+--token-file "$4"}' "$WORKER" "$COORDINATOR" "$CACHE_ROOT" "$IDLE" "$TOKEN_FILE"

#!/usr/bin/env bash
# Slurm for real (make test-slurm): munge and a one-node Slurm cluster on this machine
# (slurmctld + slurmd with a generated config under a temp folder, loopback only), a
# coordinator, the worker batch script submitted with sbatch, a frame rendered through the
# Slurm-started worker, everything torn down. Needs root (munged, slurmd) and Debian's
# slurm-wlm and munge packages (the Makefile target installs them).
# Usage: tests/slurm/run_slurm_test.sh [BUILD_DIR]
set -euo pipefail
BUILD=$(cd "${1:-build}" && pwd)
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
D=$(mktemp -d /tmp/umbra-slurm.XXXXXX)
chmod 755 "$D"
NODE=$(hostname -s)
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
CTLD_PORT=$(free_port); SLURMD_PORT=$(free_port)
PIDS=()
cleanup() {
  set +e
  [ -n "${JOB:-}" ] && scancel "$JOB" 2>/dev/null
  for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null; done
  sleep 1
  for p in "${PIDS[@]}"; do kill -9 "$p" 2>/dev/null; done
  [ -n "${MUNGED_STARTED:-}" ] && kill "$(cat "$D/munged.pid" 2>/dev/null)" 2>/dev/null
  if [ "${KEEP:-0}" = 1 ]; then echo "kept $D"; else rm -rf "$D"; fi
}
trap cleanup EXIT
fail() { echo "test-slurm: FAILED: $*"; for f in "$D"/*.log; do echo "--- $f"; tail -25 "$f"; done; exit 1; }

# munge: this test's own daemon, key and socket, so a system munged is not disturbed.
mkdir -p "$D/munge"
dd if=/dev/urandom of="$D/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$D/munge/munge.key"
munged --force --key-file="$D/munge/munge.key" --socket="$D/munge/munge.socket" \
  --pid-file="$D/munged.pid" --log-file="$D/munged.log" --seed-file="$D/munge/seed"
MUNGED_STARTED=1
for _ in $(seq 50); do [ -S "$D/munge/munge.socket" ] && break; sleep 0.1; done

mkdir -p "$D/state" "$D/spool"
cat > "$D/slurm.conf" <<CONF
ClusterName=umbratest
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$D/munge/munge.socket
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmdSpoolDir=$D/spool
StateSaveLocation=$D/state
SlurmctldLogFile=$D/slurmctld.log
SlurmdLogFile=$D/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=umbra Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$D/slurm.conf
slurmctld -D -i -f "$SLURM_CONF" >>"$D/slurmctld.log" 2>&1 &
PIDS+=($!)
sleep 1
slurmd -D -f "$SLURM_CONF" -N "$NODE" >>"$D/slurmd.log" 2>&1 &
PIDS+=($!)
for _ in $(seq 100); do
  sinfo -h -N -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)' && break
  sleep 0.2
done
sinfo -h -N -o '%N %T' | grep -qE 'idle' || fail "the Slurm node did not come up: $(sinfo -N 2>&1)"
echo "test-slurm: one-node cluster up ($(sinfo -h -N -o '%N %T %c cpus'))"

# The coordinator (outside Slurm, as a farm's would be).
"$BUILD/coordinator/umbra-coordinator" --listen 127.0.0.1:0 --port-file "$D/port" \
  --data "$D/data" --output-root "$D/out" 2>"$D/coordinator.log" &
PIDS+=($!)
for _ in $(seq 100); do [ -s "$D/port" ] && break; sleep 0.05; done
TARGET=127.0.0.1:$(cat "$D/port")

# The workers as a batch job: the project's own script, one worker per allocated node.
JOB=$(UMBRA_WORKER="$BUILD/worker/umbra-worker" UMBRA_IDLE_EXIT=5 UMBRA_CACHE="$D" \
  sbatch --parsable --nodes=1 --output="$D/workers.log" --chdir="$D" \
  "$ROOT/deploy/slurm/umbra-workers.sbatch" "$TARGET")
echo "test-slurm: worker batch job $JOB submitted"
for _ in $(seq 100); do
  [ "$(squeue -h -j "$JOB" -o %T 2>/dev/null)" = RUNNING ] && break
  sleep 0.2
done
[ "$(squeue -h -j "$JOB" -o %T)" = RUNNING ] || fail "the batch job is not running: $(squeue -j "$JOB" 2>&1)"

"$BUILD/cli/umbra" submit "$ROOT/scenes/manhole/scene.json" --coordinator "$TARGET" \
  --frames 6 --resolution 96x54 --spp 8 --tile 32 -o slurm.####.exr --wait -q \
  >"$D/submit.log" 2>&1 || fail "the job did not finish"
[ -s "$D/out/slurm.0006.exr" ] || fail "no frame written"
# The frame was rendered by the Slurm-started worker, which leaves when the queue stays empty.
for _ in $(seq 150); do
  squeue -h -j "$JOB" 2>/dev/null | grep -q . || break
  sleep 0.2
done
squeue -h -j "$JOB" 2>/dev/null | grep -q . && fail "the batch job did not end after the work"
grep -q "registered as" "$D/workers.log" || fail "the worker did not register"
DONE=$(grep -c "task [0-9]* done" "$D/workers.log" || true)
[ "$DONE" = 6 ] || fail "expected the Slurm worker to render the 6 tiles, it rendered $DONE"
echo "test-slurm: OK: frame 6 rendered by Slurm job $JOB ($DONE tiles), which then ended (--idle-exit)"
JOB=

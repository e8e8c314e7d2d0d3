# A real single-node Slurm cluster for the tests, started and stopped by the test itself (no systemd, no slurmdbd):
# its own munge key (mode 0600) and socket, a slurm.conf with this machine's CPUs and RealMemory from `slurmd -C`,
# state, spool and sockets under a short folder (Unix sockets <= 108 bytes), ports from the test's PID, daemons
# stopped by their PIDs. Sourced by tests/slurm_test.sh; exports SLURM_CONF for the client commands.
#   slurm_start   starts munged, slurmctld and slurmd and waits for the node to be idle (returns 1 when it is not)
#   slurm_stop    stops the three daemons
#   slurm_wait ID [SECONDS]   waits until job ID (and its array tasks) left the queue
#   slurm_states ID           "TASK_ID STATE" per array task (scontrol; there is no accounting database)

slurm_start() {
  slurm_dir=$(mktemp -d /tmp/slurm.XXXXXX)
  chmod 755 "$slurm_dir"
  mkdir -p "$slurm_dir/munge" "$slurm_dir/state" "$slurm_dir/spool" "$slurm_dir/log"
  dd if=/dev/urandom of="$slurm_dir/munge/key" bs=1024 count=1 2>/dev/null
  chmod 0600 "$slurm_dir/munge/key"
  munged --force --key-file="$slurm_dir/munge/key" --socket="$slurm_dir/munge/sock" \
    --pid-file="$slurm_dir/munge/pid" --log-file="$slurm_dir/log/munge.log" --seed-file="$slurm_dir/munge/seed" ||
    return 1
  local node cpus memory user port
  node=$(hostname -s)
  cpus=$(slurmd -C | sed -n 's/.*CPUs=\([0-9]*\).*/\1/p')
  memory=$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')
  user=$(id -un)
  port=$((20000 + ($$ % 10000) * 2))
  cat >"$slurm_dir/slurm.conf" <<CONF
ClusterName=p4dtest
SlurmctldHost=$node
AuthType=auth/munge
AuthInfo=socket=$slurm_dir/munge/sock
CredType=cred/munge
SlurmUser=$user
SlurmdUser=$user
SlurmctldPort=$port
SlurmdPort=$((port + 1))
StateSaveLocation=$slurm_dir/state
SlurmdSpoolDir=$slurm_dir/spool
SlurmctldPidFile=$slurm_dir/slurmctld.pid
SlurmdPidFile=$slurm_dir/slurmd.pid
SlurmctldLogFile=$slurm_dir/log/slurmctld.log
SlurmdLogFile=$slurm_dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0,bf_interval=1
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
MinJobAge=600
NodeName=$node CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=p4d Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF=$slurm_dir/slurm.conf
  slurmctld || return 1
  slurmd || return 1
  for _ in $(seq 100); do
    sinfo -h -o %t 2>/dev/null | grep -q idle && return 0
    sleep 0.1
  done
  return 1
}

slurm_stop() {
  [ -n "${slurm_dir:-}" ] || return 0
  local pid_file
  for pid_file in "$slurm_dir/slurmd.pid" "$slurm_dir/slurmctld.pid" "$slurm_dir/munge/pid"; do
    [ -f "$pid_file" ] && kill "$(cat "$pid_file")" 2>/dev/null
  done
  for pid_file in "$slurm_dir/slurmd.pid" "$slurm_dir/slurmctld.pid" "$slurm_dir/munge/pid"; do
    for _ in $(seq 50); do
      [ -f "$pid_file" ] && kill -0 "$(cat "$pid_file")" 2>/dev/null || break
      sleep 0.1
    done
  done
  rm -rf "$slurm_dir"
}

slurm_wait() {
  local id=$1 limit=${2:-120}
  for _ in $(seq $((limit * 10))); do
    [ -z "$(squeue -h -j "$id" 2>/dev/null)" ] && return 0
    sleep 0.1
  done
  return 1
}

slurm_states() {
  scontrol -o show job "$1" | sed -n 's/.*ArrayTaskId=\([0-9]*\).* JobState=\([A-Z_]*\).*/\1 \2/p; t; s/.* JobState=\([A-Z_]*\).*/- \1/p' | sort -n
}

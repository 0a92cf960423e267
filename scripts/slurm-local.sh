#!/usr/bin/env bash
# lfdem-kokkos: a single-node Slurm cluster on localhost, for trying and testing `lfdem sweep --slurm`.
#
#   scripts/slurm-local.sh start            write slurm.conf, start munged, slurmctld, slurmd; wait for the node
#   scripts/slurm-local.sh stop             cancel this cluster's jobs and stop its daemons (idempotent)
#   scripts/slurm-local.sh status           daemons' pids, sinfo and squeue
#   scripts/slurm-local.sh env              print `export SLURM_CONF=...` (eval it to use sbatch, squeue, ...)
#   scripts/slurm-local.sh wait JOBID [TIMEOUT_S]
#                                           wait (default 600 s) until JOBID and all its array tasks left the
#                                           queue, then print each task's state and exit code; exit status 0
#                                           when every task COMPLETED with exit code 0:0, 1 when one did not,
#                                           2 on timeout, 3 when slurmctld no longer knows the job
#
# Debian 12 packages `slurm-wlm` and `munge` (scripts/setup.sh installs them). No systemd: the daemons
# are started directly, all their files (config, munge key and socket, spool, state, logs, pid files)
# live in the state directory $LFDEM_SLURM_DIR (default /tmp/lfdem-slurm); nothing in /etc is touched.
# Clients find this cluster through SLURM_CONF=$LFDEM_SLURM_DIR/slurm.conf (see `env`); jobs inherit it.
# Ports: $LFDEM_SLURM_PORT (default 6817) for slurmctld and the next one for slurmd.
# The node is `localhost` (127.0.0.1) with CPUs = nproc and RealMemory = MemTotal; partition `debug`.
# Run as root (as in CI); as another user the daemons run as that user and only that user's jobs work.
set -euo pipefail

# The daemons live in /usr/sbin, which a non-root PATH may lack.
export PATH=$PATH:/usr/sbin:/sbin
D=${LFDEM_SLURM_DIR:-/tmp/lfdem-slurm}
PORT=${LFDEM_SLURM_PORT:-6817}
CONF=$D/slurm.conf
START_TIMEOUT=${LFDEM_SLURM_START_TIMEOUT:-60}
export SLURM_CONF=$CONF

die() { echo "slurm-local.sh: $*" >&2; exit 1; }

need_slurm() {
  local missing=""
  for c in munged mungekey slurmctld slurmd sbatch squeue sinfo scontrol scancel; do
    command -v "$c" >/dev/null 2>&1 || missing="$missing $c"
  done
  [ -z "$missing" ] || die "not found:$missing (install the Debian packages: apt-get install slurm-wlm munge)"
}

pid_alive() { # $1 = pid file; true when it names a live process
  [ -f "$1" ] || return 1
  local p; p=$(cat "$1" 2>/dev/null) || return 1
  [ -n "$p" ] && kill -0 "$p" 2>/dev/null
}

show_logs() {
  local f
  for f in "$D/log/munged.log" "$D/log/slurmctld.log" "$D/log/slurmd.log"; do
    [ -f "$f" ] || continue
    echo "---- last lines of $f" >&2
    tail -n 25 "$f" >&2
  done
}

write_conf() {
  local user cpus mem_mb
  user=$(id -un)
  cpus=$(nproc)
  mem_mb=$(awk '/^MemTotal:/ { printf "%d", $2 / 1024 }' /proc/meminfo)
  cat > "$CONF" <<EOF
# Written by scripts/slurm-local.sh start: single-node Slurm cluster on localhost.
ClusterName=lfdem-local
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
CredType=cred/munge
# cred_expire: also the time a requeued job waits before it may start again (default 120 s).
AuthInfo=socket=$D/munge/munge.socket,cred_expire=10
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool/%n
SlurmctldPidFile=$D/run/slurmctld.pid
SlurmdPidFile=$D/run/slurmd.pid
SlurmctldLogFile=$D/log/slurmctld.log
SlurmdLogFile=$D/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
MailProg=/bin/true
# No cgroups (containers rarely allow them), no accounting daemon.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
SwitchType=switch/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
# Test all pending jobs every 2 s (default 60 s), so a requeued task restarts within seconds.
SchedulerParameters=sched_interval=2,bf_interval=5
# Use the node as configured here even where the detected sockets/cores differ (no draining).
SlurmdParameters=config_overrides
ReturnToService=2
# A requeued or cancelled task gets SIGTERM, then SIGKILL after KillWait seconds.
KillWait=10
# Finished jobs stay visible to scontrol for an hour (slurm-local.sh wait reads their states there).
MinJobAge=3600
JobRequeue=1
NodeName=localhost NodeAddr=127.0.0.1 NodeHostname=localhost CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
}

start_munged() {
  local m=$D/munge
  # munged requires: socket directory (and all above) searchable by everyone and not writable
  # by others; key file owned by the daemon's user and unreadable by others.
  mkdir -p "$m"; chmod 0755 "$D" "$m"
  if [ ! -s "$m/munge.key" ]; then
    mungekey --create --keyfile="$m/munge.key" >/dev/null 2>&1 \
      || dd if=/dev/urandom of="$m/munge.key" bs=1024 count=1 status=none
  fi
  chmod 0400 "$m/munge.key"
  if pid_alive "$m/munged.pid"; then return; fi
  rm -f "$m/munge.socket" "$m/munge.socket.lock"
  munged --socket="$m/munge.socket" --key-file="$m/munge.key" --pid-file="$m/munged.pid" \
         --log-file="$D/log/munged.log" --seed-file="$m/munged.seed" \
    || { show_logs; die "munged did not start (log: $D/log/munged.log)"; }
  munge -n -S "$m/munge.socket" | unmunge -S "$m/munge.socket" >/dev/null \
    || { show_logs; die "munge credential round trip through $m/munge.socket failed"; }
}

node_state() { sinfo -h -n localhost -o %t 2>/dev/null | head -1; }

cmd_start() {
  need_slurm
  if pid_alive "$D/run/slurmctld.pid" && pid_alive "$D/run/slurmd.pid" && [ "$(node_state)" = idle ]; then
    echo "slurm-local: already running ($CONF)"; return 0
  fi
  cmd_stop quiet
  local p
  for p in "$PORT" $((PORT + 1)); do
    if (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; then
      die "TCP port $p on 127.0.0.1 is in use (another Slurm cluster?): choose others with LFDEM_SLURM_PORT=N (uses N and N+1)"
    fi
  done
  mkdir -p "$D/state" "$D/spool" "$D/run" "$D/log"
  rm -rf "${D:?}/state/"* "${D:?}/spool/"* "${D:?}/log/"*
  mkdir -p "$D/spool/localhost"
  write_conf
  start_munged
  # -c: start with a clean state (no jobs of an earlier cluster in this directory).
  slurmctld -c -f "$CONF" || { show_logs; die "slurmctld did not start (log: $D/log/slurmctld.log)"; }
  slurmd -c -N localhost -f "$CONF" || { show_logs; die "slurmd did not start (log: $D/log/slurmd.log)"; }
  local t0 s=""; t0=$(date +%s)
  while :; do
    s=$(node_state || true)
    case "$s" in idle) break ;; esac
    local f
    # (the pid files appear once the daemons have forked: looked at after 3 s)
    for f in slurmctld slurmd; do
      [ $(( $(date +%s) - t0 )) -ge 3 ] || break
      pid_alive "$D/run/$f.pid" && continue
      echo "slurm-local.sh: $f exited during start-up (log: $D/log/$f.log)" >&2
      show_logs; cmd_stop quiet; exit 1
    done
    if [ $(( $(date +%s) - t0 )) -ge "$START_TIMEOUT" ]; then
      echo "slurm-local.sh: node localhost not idle after ${START_TIMEOUT} s (sinfo state: '${s:-none}')" >&2
      sinfo -N -l >&2 2>&1 || true
      show_logs; cmd_stop quiet; exit 1
    fi
    sleep 1
  done
  echo "slurm-local: node localhost idle after $(( $(date +%s) - t0 )) s; use it with: export SLURM_CONF=$CONF"
}

cmd_stop() {
  local quiet=${1:-}
  # Cancel what still runs on this cluster, so that no slurmstepd outlives its slurmd.
  if pid_alive "$D/run/slurmctld.pid"; then
    scancel --user="$(id -un)" >/dev/null 2>&1 || true
    local i
    for i in $(seq 1 20); do
      [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
      sleep 0.5
    done
  fi
  local f p n
  for f in "$D/run/slurmd.pid" "$D/run/slurmctld.pid" "$D/munge/munged.pid"; do
    pid_alive "$f" || { rm -f "$f"; continue; }
    p=$(cat "$f")
    kill -TERM "$p" 2>/dev/null || true
    for n in $(seq 1 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "$p" 2>/dev/null; then kill -KILL "$p" 2>/dev/null || true; fi
    rm -f "$f"
  done
  [ -n "$quiet" ] || echo "slurm-local: stopped ($D)"
}

cmd_status() {
  local f
  for f in "$D/munge/munged.pid" "$D/run/slurmctld.pid" "$D/run/slurmd.pid"; do
    if pid_alive "$f"; then echo "$(basename "$f" .pid): running (pid $(cat "$f"))"
    else echo "$(basename "$f" .pid): not running"; fi
  done
  if pid_alive "$D/run/slurmctld.pid"; then sinfo; squeue; else return 1; fi
}

cmd_wait() {
  local job=${1:-} timeout=${2:-600}
  [ -n "$job" ] || die "usage: slurm-local.sh wait JOBID [TIMEOUT_S]"
  case "$job" in *[!0-9]*) die "wait: JOBID must be a number, got '$job'" ;; esac
  local t0 q; t0=$(date +%s)
  while :; do
    q=$(squeue -h -j "$job" -o '%i %T' 2>/dev/null || true)
    [ -z "$q" ] && break
    if [ $(( $(date +%s) - t0 )) -ge "$timeout" ]; then
      echo "slurm-local.sh wait: job $job still queued after $timeout s:" >&2
      echo "$q" >&2
      return 2
    fi
    sleep 1
  done
  local lines; lines=$(scontrol -o show job "$job" 2>/dev/null || true)
  if [ -z "$lines" ]; then
    echo "slurm-local.sh wait: job $job is no longer known to slurmctld (MinJobAge); read its output files" >&2
    return 3
  fi
  # One line per task: JobId [ArrayTaskId] JobState ExitCode StdOut.
  echo "$lines" | awk -v job="$job" '
    { id=""; aj=""; task=""; st=""; ec=""; out="";
      for (i = 1; i <= NF; i++) {
        split($i, kv, "=");
        if (kv[1] == "JobId") id = kv[2];
        else if (kv[1] == "ArrayJobId") aj = kv[2];
        else if (kv[1] == "ArrayTaskId") task = kv[2];
        else if (kv[1] == "JobState") st = kv[2];
        else if (kv[1] == "ExitCode") ec = substr($i, 10);
        else if (kv[1] == "StdOut") out = substr($i, 8);
      }
      printf "job %s: %s exit %s out %s\n", (task != "" ? aj "_" task : id), st, ec, out;
      if (st != "COMPLETED" || ec != "0:0") bad++;
    }
    END { exit bad > 0 ? 1 : 0 }' | sort -t_ -k2,2n
}

case "${1:-}" in
  start) cmd_start ;;
  stop) cmd_stop ;;
  status) cmd_status ;;
  env) echo "export SLURM_CONF=$CONF" ;;
  wait) shift; cmd_wait "$@" ;;
  -h|--help|help) sed -n 2,24p "$0" ;;
  *) echo "usage: scripts/slurm-local.sh start|stop|status|env|wait JOBID [TIMEOUT_S]" >&2; exit 2 ;;
esac

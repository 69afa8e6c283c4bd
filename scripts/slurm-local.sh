#!/usr/bin/env bash
# Starts and stops a private one-node Slurm cluster on localhost for relief's
# tests (Debian 12: slurm-wlm 22.05 and munge, from scripts/install-deps.sh).
# Everything it runs -- munged, slurmctld, slurmd -- keeps its config, key,
# socket, pid files, logs and state under STATE_DIR, so it never touches the
# system's /etc/slurm or /etc/munge daemons, and several state dirs can coexist.
#
# Usage:
#   scripts/slurm-local.sh start STATE_DIR   # start (or confirm running) and wait for the node to be idle
#   scripts/slurm-local.sh stop  STATE_DIR   # cancel its jobs, stop the daemons recorded in STATE_DIR
#   scripts/slurm-local.sh env   STATE_DIR   # print `export SLURM_CONF=...` for eval
#
# Example:
#   scripts/slurm-local.sh start /tmp/slurm && eval "$(scripts/slurm-local.sh env /tmp/slurm)"
#   sbatch --wrap 'hostname'; squeue; scripts/slurm-local.sh stop /tmp/slurm
#
# Must run as root: slurmd launches jobs as the submitting user and SlurmUser=root.
set -euo pipefail

prog=${0##*/}
usage() {
  sed -n '/^# Usage:/,/^# Must run/p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}
die() { echo "$prog: $*" >&2; exit 1; }
say() { echo "$prog: $*"; }

(($# == 2)) || usage
cmd=$1
[[ -n $2 ]] || usage
# Absolute, without a trailing slash: the path is written into slurm.conf and
# compared against the daemons' command lines.
state=$(realpath -m -- "$2")
# slurm.conf and munged options cannot carry these characters safely.
[[ $state =~ ^[A-Za-z0-9_./+-]+$ ]] || die "STATE_DIR '$state' may only contain letters, digits and _./+-"

conf=$state/slurm.conf
socket=$state/munge.socket
nodename=$(hostname -s)
export SLURM_CONF=$conf

# --- which process belongs to this state dir -------------------------------

# pid_of NAME: the pid recorded for daemon NAME, if that process is alive and
# really is NAME started for this STATE_DIR (guards against stale pid files
# and reused pids; never trust a pid file alone before sending a signal).
pid_of() {
  local name=$1 pidfile pid want arg found=0
  case $name in
    munged) pidfile=$state/munged.pid; want=--socket=$socket ;;
    slurmctld) pidfile=$state/slurmctld.pid; want=$conf ;;
    slurmd) pidfile=$state/slurmd.pid; want=$conf ;;
  esac
  [[ -r $pidfile ]] || return 1
  pid=$(tr -dc 0-9 <"$pidfile")
  [[ -n $pid && -r /proc/$pid/cmdline ]] || return 1
  local -a argv
  mapfile -d '' -t argv <"/proc/$pid/cmdline" || return 1
  ((${#argv[@]})) || return 1
  [[ ${argv[0]##*/} == "$name" ]] || return 1
  for arg in "${argv[@]:1}"; do [[ $arg == "$want" ]] && found=1; done
  ((found)) && echo "$pid"
}

# slurmstepd processes of jobs of this cluster: slurmd hands them its
# environment, which carries SLURM_CONF=<this state dir's slurm.conf>.
stepd_pids() {
  local p comm e
  local -a env
  for p in /proc/[0-9]*; do
    # Builtins only: this runs in a polling loop over every process.
    { read -r comm <"$p/comm"; } 2>/dev/null || continue
    [[ $comm == slurmstepd ]] || continue
    { mapfile -d '' -t env <"$p/environ"; } 2>/dev/null || continue
    for e in "${env[@]}"; do
      [[ $e == "SLURM_CONF=$conf" ]] && { echo "${p#/proc/}"; break; }
    done
  done
  return 0
}

# descendants PID...: every live process below the given ones (the job's own
# processes under a slurmstepd), found from the ppid field of /proc/*/stat.
descendants() {
  local -A kids=()
  local p stat rest ppid q
  for p in /proc/[0-9]*; do
    { read -r stat <"$p/stat"; } 2>/dev/null || continue
    rest=${stat##*) }
    read -r _ ppid _ <<<"$rest"
    kids[$ppid]+="${p#/proc/} "
  done
  local -a todo=("$@")
  while ((${#todo[@]})); do
    q=${todo[0]}
    todo=("${todo[@]:1}")
    for p in ${kids[$q]:-}; do
      echo "$p"
      todo+=("$p")
    done
  done
}

node_state() { timeout 10 sinfo -h -n "$nodename" -o %t 2>/dev/null | head -n1; }

healthy() {
  pid_of munged >/dev/null && pid_of slurmctld >/dev/null && pid_of slurmd >/dev/null || return 1
  [[ $(node_state) =~ ^(idle|mix|mixed|alloc|comp)$ ]]
}

# --- stop ----------------------------------------------------------------------

# The daemons are reparented to PID 1, which may take a second or two to
# reap them: a zombie has exited, though kill -0 still finds it.
running() {
  local stat
  { read -r stat <"/proc/$1/stat"; } 2>/dev/null || return 1
  stat=${stat##*) }
  [[ ${stat:0:1} != Z ]]
}

# stop_pid NAME PID: TERM, wait up to 20 s, then KILL.
stop_pid() {
  local name=$1 pid=$2 i
  kill -TERM "$pid" 2>/dev/null || return 0
  for ((i = 0; i < 200; i++)); do
    running "$pid" || { say "stopped $name ($pid)"; return 0; }
    sleep 0.1
  done
  echo "$prog: $name ($pid) ignored SIGTERM for 20 s, killing it" >&2
  kill -KILL "$pid" 2>/dev/null || true
  sleep 0.2
}

do_stop() {
  local pid i name stopped=0 jobs
  # Cancel this cluster's jobs first so slurmd's job steps end with it rather
  # than outliving it (slurmstepd is not slurmd's child).
  if pid_of slurmctld >/dev/null; then
    jobs=$(timeout 10 squeue -h -o %A 2>/dev/null | tr '\n' ' ' || true)
    if [[ -n ${jobs// /} ]]; then
      # shellcheck disable=SC2086  # a list of job ids
      timeout 10 scancel $jobs 2>/dev/null || true
      for ((i = 0; i < 100; i++)); do
        [[ -z $(stepd_pids) ]] && break
        sleep 0.1
      done
    fi
  fi
  # Reverse start order: the node, the controller, then munge (which both use).
  for name in slurmd slurmctld munged; do
    if pid=$(pid_of "$name"); then
      stop_pid "$name" "$pid"
      stopped=1
    fi
  done
  # Job steps whose slurmd is gone would run on as orphans, and so would the
  # job's processes under them: kill the step and everything below it.
  local -a steps
  mapfile -t steps < <(stepd_pids)
  if ((${#steps[@]})); then
    echo "$prog: killing leftover job steps: ${steps[*]}" >&2
    # shellcheck disable=SC2046  # a list of pids
    kill -KILL "${steps[@]}" $(descendants "${steps[@]}") 2>/dev/null || true
  fi
  rm -f "$state/munged.pid" "$state/slurmctld.pid" "$state/slurmd.pid"
  ((stopped)) || say "nothing was running for $state"
  return 0
}

# --- start ---------------------------------------------------------------------

# Two distinct TCP ports free on 127.0.0.1, drawn below Linux's ephemeral range
# (32768+) so that the kernel does not hand them to an outgoing connection
# between now and the daemons' bind.
free_ports() {
  python3 - <<'EOF'
import random, socket
found = []
for port in random.sample(range(20000, 32000), 2000):
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        s.bind(("127.0.0.1", port))
        found.append(port)
    except OSError:
        continue
    finally:
        s.close()
    if len(found) == 2:
        break
print(*found)
EOF
}

show_logs() {
  local f
  for f in munged.log slurmctld.log slurmd.log; do
    [[ -f $state/$f ]] || continue
    echo "----- tail of $state/$f" >&2
    tail -n 25 "$state/$f" >&2
  done
}

fail_start() {
  echo "$prog: $*" >&2
  show_logs
  do_stop >&2
  exit 1
}

write_conf() {
  local ctld_port=$1 slurmd_port=$2 cpus mem_mb
  cpus=$(nproc)
  # Memory is not a consumable here (CR_Core); RealMemory only has to stay
  # below what slurmd detects, or the node would be drained.
  mem_mb=$(awk '/^MemTotal:/ {print int($2 / 1024 / 2)}' /proc/meminfo)
  ((mem_mb > 4096)) && mem_mb=4096
  cat >"$conf" <<EOF
# Generated by scripts/slurm-local.sh for relief's tests; rewritten at each start.
ClusterName=relief
# Must name this host as \`hostname -s\` prints it, or slurmctld refuses to start.
SlurmctldHost=$nodename(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root

# Our own munged: clients, daemons and job credentials all use its socket.
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket

# No cgroups (containers rarely allow them), no accounting database.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none

# One core per task, so \`nproc\` one-core jobs run side by side.
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
# sbatch jobs start only at a scheduling pass, and batch_sched_delay (3 s by
# default) spaces those out; with 0 a job starts within slurmctld's 1 s tick.
SchedulerParameters=batch_sched_delay=0

StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
PlugStackConfig=$state/plugstack.conf

# A node that comes back after a restart is usable at once.
ReturnToService=2
# Finished jobs stay visible to \`scontrol show job\` for 5 minutes (no sacct here).
MinJobAge=300
SlurmctldTimeout=30
SlurmdTimeout=60
InactiveLimit=0
# Cancelled jobs get SIGKILL 2 s after SIGTERM, so stop and scancel are quick.
KillWait=2
# Trust this file over what slurmd detects inside a container.
SlurmdParameters=config_overrides
# No mail from a test cluster (the default /bin/mail is not installed).
MailProg=/bin/true

# CPUs alone, no sockets/cores/threads: each CPU then counts as a core, so
# CR_Core runs \`nproc\` one-core tasks at once on hyperthreaded hosts too.
NodeName=$nodename NodeAddr=127.0.0.1 NodeHostname=$nodename CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=debug Nodes=$nodename Default=YES MaxTime=INFINITE State=UP
EOF
  # An empty plugin stack, so the system's /etc/slurm/plugstack.conf.d is not read.
  : >"$state/plugstack.conf"
}

do_start() {
  local bin ctld_port slurmd_port i st n
  (($(id -u) == 0)) || die "must run as root (slurmd and SlurmUser=root need it)"
  for bin in munged munge unmunge slurmctld slurmd sinfo squeue sdiag python3; do
    command -v "$bin" >/dev/null || die "$bin not found: run scripts/install-deps.sh (slurm-wlm, munge)"
  done
  mkdir -p "$state"
  # munged refuses a key or socket in a directory others may write to, and
  # warns if others cannot reach the socket (the key itself is 0400).
  chmod 0755 "$state"

  if healthy; then
    say "already running for $state (node $(node_state))"
    return 0
  fi
  # Whatever is left of an earlier start that is no longer whole.
  do_stop >/dev/null

  if [[ ! -s $state/munge.key ]]; then
    rm -f "$state/munge.key"
    if command -v mungekey >/dev/null; then
      mungekey --create --keyfile="$state/munge.key" --bits=1024
    else
      dd if=/dev/urandom of="$state/munge.key" bs=1 count=1024 status=none
    fi
  fi
  chmod 0400 "$state/munge.key"

  # --force: munged refuses to start when any parent of its key, socket or log
  # is group/world-writable without the sticky bit (a build dir may be); for a
  # throwaway realm on one machine that is only a warning.
  rm -f "$socket" "$socket.lock" "$state/munged.log"
  "$(command -v munged)" --socket="$socket" --key-file="$state/munge.key" \
    --pid-file="$state/munged.pid" --log-file="$state/munged.log" \
    --seed-file="$state/munged.seed" --force ||
    fail_start "munged did not start"
  for ((i = 0; i < 50; i++)); do
    munge -n -S "$socket" 2>/dev/null | unmunge -S "$socket" >/dev/null 2>&1 && break
    sleep 0.1
  done
  ((i < 50)) || fail_start "munged does not answer on $socket"

  read -r ctld_port slurmd_port < <(free_ports)
  [[ -n ${slurmd_port:-} ]] || fail_start "found no free ports on 127.0.0.1"
  write_conf "$ctld_port" "$slurmd_port"
  # Fresh controller and node state: tests want job ids and queues from nothing.
  rm -rf "$state/ctld" "$state/spool"
  mkdir -p "$state/ctld" "$state/spool"
  rm -f "$state/slurmctld.log" "$state/slurmd.log"

  # Both daemonize and write their pid files; -f is what pid_of matches on.
  "$(command -v slurmctld)" -f "$conf" || fail_start "slurmctld did not start"
  "$(command -v slurmd)" -f "$conf" -N "$nodename" || fail_start "slurmd did not start"

  # A deadline rather than a count: one sinfo may itself wait on a slow controller.
  local deadline=$((SECONDS + 30))
  while :; do
    st=$(node_state || true)
    [[ $st == idle ]] && break
    ((SECONDS < deadline)) || break
    sleep 0.2
  done
  [[ $st == idle ]] || fail_start "node $nodename is '${st:-unreachable}' after 30 s, not idle"
  if ! pid_of slurmctld >/dev/null || ! pid_of slurmd >/dev/null; then
    fail_start "a daemon exited right after starting"
  fi
  # slurmctld's first scheduling pass comes ~3 s after it starts; a job
  # submitted before then waits for it, so wait here once instead.
  deadline=$((SECONDS + 10))
  while :; do
    n=$(timeout 10 sdiag 2>/dev/null | awk '/^Main schedule/ {m = 1} m && /Total cycles:/ {print $3; exit}')
    ((${n:-0} > 0)) && break
    ((SECONDS < deadline)) || { echo "$prog: warning: no scheduling pass yet" >&2; break; }
    sleep 0.2
  done
  say "running for $state: controller $nodename:$ctld_port, slurmd :$slurmd_port, node idle"
  say "use: eval \"\$($0 env $state)\""
}

case $cmd in
  start) do_start ;;
  stop) do_stop ;;
  env) printf 'export SLURM_CONF=%q\n' "$conf" ;;
  *) usage ;;
esac

#!/usr/bin/env bash
# A one-node Slurm cluster on 127.0.0.1, for gpf's tests and for trying `gpf sweep --slurm` on a
# laptop (docs/cluster.md):
#
#   scripts/local-slurm.sh start    # returns once the node is idle; prints export SLURM_CONF=...
#   scripts/local-slurm.sh status   # exit 0 when its daemons are running
#   scripts/local-slurm.sh stop     # cancels its jobs, stops the daemons it started, removes its state
#
# The configuration is scripts/local-slurm/slurm.conf; munged, slurmctld and slurmd keep their
# state, sockets and logs in one temporary folder, $GPF_SLURM_STATE (default
# ${TMPDIR:-/tmp}/gpf-local-slurm-<uid>), and run as the user who starts them. The Slurm commands
# find this cluster through SLURM_CONF=$GPF_SLURM_STATE/slurm.conf. Ports: $GPF_SLURM_PORT for
# slurmctld (default 16817) and the next one for slurmd, so that a real Slurm on the same
# machine is not disturbed. Packages: slurmctld slurmd slurm-client munge (scripts/install-deps.sh).
set -euo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
state="${GPF_SLURM_STATE:-${TMPDIR:-/tmp}/gpf-local-slurm-$(id -u)}"
ctld_port="${GPF_SLURM_PORT:-16817}"
slurmd_port=$((ctld_port + 1))
conf="$state/slurm.conf"
export SLURM_CONF="$conf"
PATH="$PATH:/usr/sbin:/sbin"

say() { echo "local-slurm: $*" >&2; }
die() {
  say "$*"
  exit 1
}

# The pid in $1 if that process is alive and is the daemon $2 started with our state folder.
live_pid() {
  local file="$1" name="$2" pid
  [ -s "$file" ] || return 1
  pid="$(cat "$file")"
  [ -r "/proc/$pid/cmdline" ] || return 1
  tr '\0' ' ' <"/proc/$pid/cmdline" | grep -q "$name" || return 1
  # Our own daemons: munged was given our socket, the Slurm daemons read SLURM_CONF=$conf.
  if [ "$name" = munged ]; then
    tr '\0' ' ' <"/proc/$pid/cmdline" | grep -qF "$state/" || return 1
  else
    tr '\0' '\n' <"/proc/$pid/environ" 2>/dev/null | grep -qxF "SLURM_CONF=$conf" || return 1
  fi
  echo "$pid"
}

running() {
  live_pid "$state/munge/munged.pid" munged >/dev/null &&
    live_pid "$state/slurmctld.pid" slurmctld >/dev/null &&
    live_pid "$state/slurmd.pid" slurmd >/dev/null
}

logs() {
  for f in "$state/munge/munged.log" "$state/slurmctld.log" "$state/slurmd.log"; do
    [ -s "$f" ] && { echo "--- $f (last lines)"; tail -n 15 "$f"; }
  done >&2
  return 0
}

# Waits up to 10 s for the daemon $2 to be alive under its pid file $1.
wait_for_pid() {
  local t
  for t in $(seq 1 100); do
    live_pid "$1" "$2" >/dev/null && return 0
    sleep 0.1
  done
  logs
  die "$2 did not start (no live process under $1 after 10 s)"
}

start() {
  for tool in munged mungekey slurmctld slurmd sinfo sbatch squeue scontrol; do
    command -v "$tool" >/dev/null ||
      die "$tool not found: install Debian's slurmctld slurmd slurm-client munge (scripts/install-deps.sh)"
  done
  if running; then
    say "already running in $state"
    echo "export SLURM_CONF=$conf"
    return 0
  fi
  # Leftovers of a cluster that died are cleared; a live one of ours was handled above.
  stop_daemons quietly
  rm -rf "$state"
  mkdir -p "$state"
  chmod 700 "$state"
  mkdir -p "$state/munge" "$state/slurmctld" "$state/slurmd"
  chmod 700 "$state/munge"

  local user cpus
  user="$(id -un)"
  cpus="$(nproc)"
  sed -e "s|@STATE@|$state|g" -e "s|@USER@|$user|g" -e "s|@CPUS@|$cpus|g" \
    -e "s|@CTLD_PORT@|$ctld_port|g" -e "s|@SLURMD_PORT@|$slurmd_port|g" \
    -e "s|@HOSTNAME@|$(hostname -s)|g" "$here/local-slurm/slurm.conf" >"$conf"

  # munge: a fresh key, its own socket; --force because a temporary folder's parent (/tmp) is
  # writable by all, which munged would otherwise refuse.
  mungekey --create --keyfile="$state/munge/munge.key" 2>/dev/null ||
    dd if=/dev/urandom of="$state/munge/munge.key" bs=1024 count=1 status=none
  chmod 600 "$state/munge/munge.key"
  munged --force --key-file="$state/munge/munge.key" --socket="$state/munge/munge.socket" \
    --pid-file="$state/munge/munged.pid" --log-file="$state/munge/munged.log" \
    --seed-file="$state/munge/munged.seed" || {
    logs
    die "munged did not start"
  }
  slurmctld -f "$conf" || {
    logs
    die "slurmctld did not start"
  }
  slurmd -f "$conf" -N gpf-local || {
    logs
    die "slurmd did not start"
  }
  # The daemons write their pid files a moment after they fork into the background: until then
  # a missing pid file is not a stopped daemon.
  wait_for_pid "$state/munge/munged.pid" munged
  wait_for_pid "$state/slurmctld.pid" slurmctld
  wait_for_pid "$state/slurmd.pid" slurmd
  # The node is idle once slurmd has registered with slurmctld.
  local node_state="" deadline=$((SECONDS + 60))
  while [ $SECONDS -lt $deadline ]; do
    live_pid "$state/slurmctld.pid" slurmctld >/dev/null || {
      logs
      die "slurmctld stopped"
    }
    live_pid "$state/slurmd.pid" slurmd >/dev/null || {
      logs
      die "slurmd stopped"
    }
    node_state="$(timeout 5 sinfo -h -n gpf-local -o %T 2>/dev/null || true)"
    [ "$node_state" = idle ] && break
    sleep 0.5
  done
  if [ "$node_state" != idle ]; then
    logs
    die "the node did not become idle within 60 s (state: ${node_state:-none})"
  fi
  say "running in $state: node gpf-local idle with $cpus CPUs"
  echo "export SLURM_CONF=$conf"
}

# Stops the daemons whose pid files are in our state folder (and are ours): no other process.
stop_daemons() {
  local name file pid pids=()
  for name in slurmd slurmctld munged; do
    case "$name" in
      munged) file="$state/munge/munged.pid" ;;
      *) file="$state/$name.pid" ;;
    esac
    if pid="$(live_pid "$file" "$name")"; then
      kill -TERM "$pid" 2>/dev/null || true
      pids+=("$pid")
    fi
  done
  local t
  for pid in "${pids[@]}"; do
    for t in $(seq 1 100); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -0 "$pid" 2>/dev/null && kill -KILL "$pid" 2>/dev/null
  done
  [ "${1:-}" = quietly ] || [ ${#pids[@]} -eq 0 ] || say "stopped ${#pids[@]} daemon(s) of $state"
  return 0
}

stop() {
  if running; then
    # Jobs of this cluster only (SLURM_CONF is ours): their processes end with them.
    scancel --full --quiet --user="$(id -un)" 2>/dev/null || true
    local t
    for t in $(seq 1 40); do
      [ -z "$(squeue -h -t running,completing -o %i 2>/dev/null)" ] && break
      sleep 0.25
    done
  fi
  stop_daemons
  [ -d "$state" ] && rm -rf "$state"
  return 0
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status)
    if running; then
      say "running in $state"
      echo "export SLURM_CONF=$conf"
    else
      say "not running ($state)"
      exit 1
    fi
    ;;
  *)
    echo "usage: $0 start|stop|status" >&2
    exit 2
    ;;
esac

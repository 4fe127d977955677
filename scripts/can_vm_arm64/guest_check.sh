#!/bin/sh
# Runs inside the emulated arm64 vehicle computer (scripts/can_vm_arm64/run.sh), busybox sh:
#   1. brings can0 and can1 (two SJA1000 controllers on kvaser_pci boards, one qemu CAN bus)
#      up with `ip link set canN type can bitrate 1000000` and prints the bit timing the
#      driver reports;
#   2. sends frames can0 -> can1 and can1 -> can0 with cangen and counts them with candump and
#      the drivers' tx/rx counters, on both sides;
#   3. installs the arm64 auv-fw package with dpkg -i and runs auv_fw --help;
#   4. runs the installed auv_fw on can0 (classic CAN) for a few seconds, counts its frames on
#      can1, and stops it with SIGTERM (it must exit 0);
#   5. with the simulator in the initramfs (run.sh --sim): the closed loop, 4 x auv_fw on can0
#      and the simulator on can1, equal to the in-process SIL bit for bit.
# Prints "CAN VM CHECK: PASS" or "... FAIL" and exits 0 / 1.
n=200
fail=0
# Debian's static busybox runs its own applets before PATH (ip, dpkg are applets there): the
# real tools by their paths.
ip() { /bin/ip "$@"; }
dpkg() { /usr/bin/dpkg "$@"; }
dpkg_query() { /usr/bin/dpkg-query "$@"; }
say() { echo "can_vm_arm64: $*"; }
bad() { echo "can_vm_arm64: FAIL: $*"; fail=1; }

for i in 0 1; do
  dev=can$i
  [ -d /sys/class/net/$dev ] || { bad "$dev missing (kvaser_pci not probed)"; continue; }
  ip link set $dev type can bitrate 1000000 || bad "ip link set $dev type can bitrate 1000000"
  ip link set $dev up || bad "ip link set $dev up"
  timing=$(ip -details link show $dev | grep -o 'bitrate [0-9]* sample-point [0-9.]*' | head -1)
  state=$(ip -details link show $dev | grep -o 'state [A-Z-]*' | tail -1)
  drv=$(basename "$(readlink /sys/class/net/$dev/device/driver)")
  say "$dev up: $timing, $state, driver $drv ($(cat /sys/class/net/$dev/mtu)-byte MTU: classic CAN)"
done

# Frames through the real driver, both directions.
transfer() {
  from=$1; to=$2; id=$3
  tx0=$(cat /sys/class/net/$from/statistics/tx_packets)
  rx0=$(cat /sys/class/net/$to/statistics/rx_packets)
  candump -n $n $to >/tmp/rx_$to.log &
  dump=$!
  sleep 1  # candump's socket is bound before the first frame goes out
  cangen $from -n $n -g 1 -I $id -L 8 -D i || bad "cangen $from"
  i=0
  while kill -0 $dump 2>/dev/null && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
  kill $dump 2>/dev/null
  got=$(grep -c " $id " /tmp/rx_$to.log)
  tx=$(($(cat /sys/class/net/$from/statistics/tx_packets) - tx0))
  rx=$(($(cat /sys/class/net/$to/statistics/rx_packets) - rx0))
  say "$from -> $to: cangen sent $n frames (id $id), $from tx_packets +$tx; candump on $to counted $got, $to rx_packets +$rx"
  [ "$got" -eq $n ] && [ "$tx" -eq $n ] && [ "$rx" -eq $n ] || bad "$from -> $to: counts differ"
  first=$(head -1 /tmp/rx_$to.log | tr -s ' ')
  last=$(tail -1 /tmp/rx_$to.log | tr -s ' ')
  say "$to first:$first  last:$last"
}
transfer can0 can1 123
transfer can1 can0 321

# The package, installed by dpkg on the vehicle computer.
if dpkg -i /auv-fw.deb >/tmp/dpkg.log 2>&1; then
  say "dpkg -i auv-fw.deb: $(dpkg_query -W -f='${Package} ${Version} ${Architecture}: ${Status}' auv-fw)"
  say "conffiles: $(dpkg_query -s auv-fw | sed -n '/^Conffiles:/{n;p}' | tr -s ' ')"
else
  cat /tmp/dpkg.log
  bad "dpkg -i auv-fw.deb"
fi
if help=$(/usr/bin/auv_fw --help 2>&1); then
  say "auv_fw --help: $(echo "$help" | head -1)"
else
  bad "auv_fw --help"
fi

# The installed controller on the real driver: classic CAN on can0, frames counted on can1.
if [ -x /usr/bin/auv_fw ]; then
  if echo "$help" | grep -q -- '--config'; then
    sed -e 's/^mode = "fd"/mode = "classic"/' -e '/^data_bitrate/d' /etc/auv-fw/vehicle.toml >/tmp/vm.toml
    set -- --config /tmp/vm.toml
  else
    set -- --scenario /paper.toml --vehicle 1 --bus socketcan:can0 --classic
  fi
  rx0=$(cat /sys/class/net/can1/statistics/rx_packets)
  candump can1 >/tmp/fw_frames.log &
  dump=$!
  sleep 1
  /usr/bin/auv_fw "$@" >/tmp/fw.log 2>&1 &
  fw=$!
  sleep 4
  kill -TERM $fw
  wait $fw
  rc=$?
  kill $dump 2>/dev/null
  frames=$(wc -l </tmp/fw_frames.log)
  say "auv_fw $* on can0 for 4 s: $frames frames on can1 (rx_packets +$(($(cat /sys/class/net/can1/statistics/rx_packets) - rx0))); SIGTERM -> exit $rc"
  sed 's/^/can_vm_arm64:   auv_fw: /' /tmp/fw.log | tail -3
  [ "$rc" -eq 0 ] || bad "auv_fw did not exit 0 on SIGTERM"
  [ "$frames" -gt 0 ] || bad "no frames from auv_fw on the bus"
fi

# The closed loop through the real driver, when the simulator was put in the initramfs
# (run.sh --sim): the simulator on can1, one installed auv_fw per vehicle on can0 (lockstep,
# classic CAN), compared with the in-process SIL bit for bit. Every frame is counted on both
# controllers, and no receive queue may have overflowed (a lost frame loses its transfer).
if [ -x /auv_can_sil ]; then
  echo "$help" | grep -q -- '--config' || bad "the installed auv_fw has no --config flag"
  secs=$(cat /closed_loop_seconds)
  /auv_can_sil -s /paper.toml --classic --bus socketcan:can1 --vehicle-interface can0 -q \
    --write-vehicle-files /tmp
  for d in can0 can1; do
    eval "${d}_tx0=$(cat /sys/class/net/$d/statistics/tx_packets) ${d}_rx0=$(cat /sys/class/net/$d/statistics/rx_packets)"
  done
  pids=""
  for v in 1 2 3 4; do
    /usr/bin/auv_fw --config /tmp/vehicle$v.toml --lockstep --idle-exit 60 >/tmp/fw$v.log 2>&1 &
    pids="$pids $!"
  done
  t0=$(date +%s)
  /auv_can_sil -s /paper.toml --duration "$secs" --bus socketcan:can1 --classic \
    --check-equivalence >/tmp/sil.log 2>&1
  rc=$?
  fw_rc=0
  for p in $pids; do wait $p || fw_rc=1; done
  say "closed loop: simulator on can1, 4 x installed auv_fw on can0 (classic CAN, 1 Mbit/s), $secs s of mission in $(($(date +%s) - t0)) s: auv_can_sil exit $rc, auv_fw exits $([ $fw_rc -eq 0 ] && echo 0 || echo non-zero)"
  c0tx=$(($(cat /sys/class/net/can0/statistics/tx_packets) - can0_tx0))
  c0rx=$(($(cat /sys/class/net/can0/statistics/rx_packets) - can0_rx0))
  c1tx=$(($(cat /sys/class/net/can1/statistics/tx_packets) - can1_tx0))
  c1rx=$(($(cat /sys/class/net/can1/statistics/rx_packets) - can1_rx0))
  say "closed loop frames: can0 (auv_fw) tx_packets +$c0tx, can1 (simulator) rx_packets +$c1rx; can1 tx_packets +$c1tx, can0 rx_packets +$c0rx"
  grep -E "frames sent by the simulator|simulator bus" /tmp/sil.log | sed 's/^ */can_vm_arm64:   /'
  for v in 1 2 3 4; do
    steps=$(grep -o 'steps=[0-9]*' /tmp/fw$v.log | head -1)
    drops=$(sed -n 's/.*dropped://p' /tmp/fw$v.log | tr ' ' '\n' | awk -F= '$2 > 0' | tr '\n' ' ')
    bus=$(sed -n 's/^auv_fw vehicle [0-9]* bus: //p' /tmp/fw$v.log)
    say "  vehicle $v: $steps, bus $bus, decoder drops: ${drops:-none}"
    [ -z "$drops" ] || bad "vehicle $v dropped frames: $drops"
    echo "$bus" | grep -q 'rx_overflow=0$' || bad "vehicle $v: its receive queue overflowed ($bus)"
  done
  grep -E "^equivalence" /tmp/sil.log | sed 's/^/can_vm_arm64: closed loop /'
  [ "$c0tx" -eq "$c1rx" ] && [ "$c1tx" -eq "$c0rx" ] || bad "closed loop: frame counts differ between the controllers"
  grep -q 'rx overflow 0$' /tmp/sil.log || bad "the simulator's receive queue overflowed"
  [ $fw_rc -eq 0 ] || { tail -3 /tmp/fw*.log; bad "an auv_fw process did not exit 0"; }
  grep -q 'equivalence: identical' /tmp/sil.log || { tail -5 /tmp/sil.log; bad "closed loop not identical to the in-process SIL"; }
fi

if [ $fail -eq 0 ]; then echo "CAN VM CHECK: PASS"; else echo "CAN VM CHECK: FAIL"; fi
exit $fail

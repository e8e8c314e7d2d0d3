#!/usr/bin/env bash
# Each room links only the heavy libraries it uses (docs/architecture.md): reads the link line of each test binary
# (it links its room's library and everything that pulls in) from the Ninja build and fails when a library of
# another room appears. Usage: link_lines_test.sh NINJA BUILD_DIR
set -u
ninja=$1
build=$2
failed=0
# target: the patterns its link line must not contain
declare -A forbidden=(
  [geometry_test]="libpcl_ liboctomap libmujoco libEGL libgmp libtorch libceres libapriltag libhdf5 librosbag"
  [lift_test]="liboctomap libmujoco libEGL libgmp libtorch libceres libapriltag libhdf5"
  [segment_test]="libmujoco libEGL libgmp libtorch libceres libapriltag libhdf5"
  [calib_test]="libpcl_ liboctomap libmujoco libEGL libgmp libtorch libhdf5 librosbag"
  [tracks_test]="libpcl_ liboctomap libmujoco libEGL libgmp libtorch libceres libapriltag"
  [sim_test]="libpcl_ liboctomap libgmp libtorch libceres libapriltag"
  [tracker_test]="libpcl_ liboctomap libmujoco libEGL libtorch libceres libapriltag"
  [export_test]="libpcl_ liboctomap libmujoco libEGL libgmp libtorch libceres libapriltag"
  [train_test]="libpcl_ liboctomap libmujoco libEGL libgmp libceres libapriltag"
  [robomimic_episode_test]="libpcl_ liboctomap libmujoco libEGL libgmp libtorch libceres libapriltag librosbag"
  [rosbag_test]="libpcl_ liboctomap libmujoco libEGL libgmp libtorch libceres libapriltag libhdf5"
  [rollout_test]="libpcl_ liboctomap libgmp libceres libapriltag librosbag"
  [p4d]="libtorch libc10"  # the torch commands are p4d-train's (annotate/commands.h)
)
for target in "${!forbidden[@]}"; do
  line=$("$ninja" -C "$build" -t commands "$target" 2>/dev/null | tail -n 1)
  if [ -z "$line" ]; then
    echo "FAIL $target: no link line found in $build"
    failed=1
    continue
  fi
  for pattern in ${forbidden[$target]}; do
    if grep -q -- "$pattern" <<<"$line"; then
      echo "FAIL $target links $pattern"
      failed=1
    fi
  done
done
[ "$failed" -eq 0 ] && echo "ok   ${#forbidden[@]} link lines hold only their rooms' libraries"
exit "$failed"

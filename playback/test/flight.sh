# Sourced by the playback tests: flies the test flight into $work (a few seconds of the figure-8
# through trajectories/rings.yaml over an S-curve at the paper's speeds).
# Needs: $coni, $source (the repository), $work.
flight_seconds=${flight_seconds:-6}
"$coni" author "$source/trajectories/figure8.yaml" -o "$work/figure8.csv" >/dev/null
fly() {
  "$coni" fly --ref "$work/figure8.csv" --scene "$source/trajectories/rings.yaml" --motion s-curve \
    --set motion.speed_mps=0.15 --set motion.s_curve.speed_amplitude_mps=0.19 \
    --set motion.s_curve.speed_second_harmonic_mps=0.04 --duration "$flight_seconds" "$@" >/dev/null
}

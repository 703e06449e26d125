# awk -f model_close.awk A.ssdbn B.ssdbn: every number of the two model files agrees within
# |a - b| <= 1e-9 (|a| + |b|) + 1e-12 (docs/scale.md: sharded EM adds the same sums in
# another order), every other token is equal; prints the largest relative difference, exit 1
# (naming the line) when they differ. Used by test_scale.sh and test_slurm.sh.
NR == FNR { a[FNR] = $0; na = FNR; next }
{
  nb = FNR
  n = split(a[FNR], x, " ")
  if (split($0, y, " ") != n) { print "line " FNR ": token count differs"; bad = 1; next }
  for (i = 1; i <= n; i++) {
    if (x[i] == y[i]) continue
    if (x[i] !~ /^[-+0-9.eE]+$/) { print "line " FNR ": " x[i] " vs " y[i]; bad = 1; continue }
    d = x[i] - y[i]; if (d < 0) d = -d
    s = (x[i] < 0 ? -x[i] : x[i]) + (y[i] < 0 ? -y[i] : y[i])
    if (d > 1e-9 * s + 1e-12) { print "line " FNR ": " x[i] " vs " y[i]; bad = 1 }
    if (s > 0 && d / s > m) m = d / s
  }
}
END {
  if (na != nb) { print "line counts differ: " na " vs " nb; bad = 1 }
  printf "max relative difference %.3g\n", m
  exit bad
}

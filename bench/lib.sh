# Helpers shared by the bench scripts (sourced, not run).

# median: the median of the numbers on stdin, one per line (nothing for
# no input; the mean of the middle two for an even count).
median() {
  sort -n | awk '{ v[NR] = $1 } END { if (NR) print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'
}

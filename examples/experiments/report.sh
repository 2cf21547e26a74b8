#!/bin/sh
# From the finished runs in DIR/runs/*/log.csv: all logs in one table
# (logs.csv, with the terrain kind added), mean and standard deviation over
# starts against path length (curves.csv), the figures (gnuplot PNG) and the
# summary table (summary.md).
#   sh examples/experiments/report.sh DIR
set -eu
here=$(cd "$(dirname "$0")" && pwd)
. "$here/params.sh"
dir=$1
tmp=$dir/.report.$$
remove_on_exit "$tmp"
mkdir -p "$tmp"

# logs.csv: the terrain kind, then each run's own columns.
first=1
for log in "$dir"/runs/*/log.csv; do
    [ -f "$log" ] || { echo "report: no finished run in $dir/runs" >&2; exit 1; }
    run=$(basename "$(dirname "$log")")
    kind=${run%%-*}
    if [ "$first" = 1 ]; then sed -n '1s/^/terrain,/p' "$log"; first=0; fi
    sed -n "2,\$s/^/$kind,/p" "$log"
done > "$tmp/logs.csv"

# curves.csv: per terrain, scenario, method and score point (multiples of
# SCORE_EVERY, which every run logs), mean and standard deviation over starts.
awk -F, -v every="$SCORE_EVERY" -v w="$SUMMARY_WINDOW" -v metric="$SUMMARY_METRIC" '
    NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; rug = metric "_" w "m"; gsub(/\./, "p", rug)
              if (!(rug in c)) { print "report: no column " rug > "/dev/stderr"; exit 1 }
              print "terrain,scenario,method,path_m,starts,to_truth_mean_m,to_truth_sd_m,from_truth_mean_m,from_truth_sd_m," rug "," rug "_sd,observed_area_m2,observed_area_sd_m2"
              next }
    { p = $c["path_m"] + 0; if (p / every != int(p / every + 1e-9)) next
      k = $c["terrain"] SUBSEP $c["scenario"] SUBSEP $c["method"] SUBSEP p
      if (!(k in n)) order[++m] = k
      n[k]++
      add(k, 1, $c["to_truth_mean_m"]); add(k, 2, $c["from_truth_mean_m"]); add(k, 3, $c[rug]); add(k, 4, $c["observed_area_m2"]) }
    function add(k, j, v) { if (v == "") return; cnt[k, j]++; s[k, j] += v; q[k, j] += v * v }
    function mean(k, j) { return cnt[k, j] ? s[k, j] / cnt[k, j] : "" }
    function sd(k, j,   mu, var) { if (!cnt[k, j]) return ""; mu = s[k, j] / cnt[k, j]; var = q[k, j] / cnt[k, j] - mu * mu; return var > 0 ? sqrt(var) : 0 }
    END { for (i = 1; i <= m; i++) { k = order[i]; split(k, f, SUBSEP)
            printf "%s,%s,%s,%s,%d", f[1], f[2], f[3], f[4], n[k]
            for (j = 1; j <= 4; j++) printf ",%s,%s", mean(k, j), sd(k, j)
            printf "\n" } }' "$tmp/logs.csv" > "$tmp/curves.csv"

# summary.md, three tables per terrain and scenario:
#  - where each method stands at the end of its run (last row): rugosity MSE
#    and mesh error, mean and sd over starts, the MSE against the sonar-only
#    prior's (the prior scenario's row at path 0), and the ground the camera
#    observed per metre flown;
#  - the path length each method needs to reach three levels: 90 % and 80 %
#    of the sonar-only prior's rugosity MSE, and the level zamboni reaches
#    at the end of its budget (the mean over its starts of its last row):
#    the levels a static survey reaches, so that every method can be
#    measured against them (half the prior's MSE is below what full
#    coverage reaches on these terrains).
awk -F, -v w="$SUMMARY_WINDOW" -v metric="$SUMMARY_METRIC" -v scoring="$(scoring_words)" '
    NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; rug = metric "_" w "m"; gsub(/\./, "p", rug); next }
    { t = $c["terrain"]; sc = $c["scenario"]; me = $c["method"]; st = $c["start"]; p = $c["path_m"] + 0; v = $c[rug]
      g = t SUBSEP sc SUBSEP me; r = g SUBSEP st
      if (!(r in seen)) { seen[r] = 1; runs[++nr] = r; if (!(g in gm)) { gm[g] = 1; groups[++ng] = g } }
      last_p[r] = p; last_v[r] = v; last_mesh[r] = $c["to_truth_mean_m"]; last_area[r] = $c["observed_area_m2"]; last_transit[r] = ("transit_share" in c) ? $c["transit_share"] : ""; last_loops[r] = ("loops" in c) ? $c["loops"] : ""
      if (v == "") next
      if (sc == "prior" && p == 0) { ref[t] += v; nref[t]++ }
      rows[r] = rows[r] " " p ":" v
      if (!((g SUBSEP p) in gn)) gpaths[g] = gpaths[g] " " p
      gn[g SUBSEP p]++; gs[g SUBSEP p] += v }
    function first_below(r, level,   a, i, pv, n) { n = split(rows[r], a, " ")
      for (i = 1; i <= n; i++) { split(a[i], pv, ":"); if (pv[2] + 0 <= level) return pv[1] + 0 }
      return -1 }
    function prior_of(t) { return nref[t] ? ref[t] / nref[t] : "" }
    function stats(x, n,   i, s, q, mu) { s = 0; q = 0; for (i = 1; i <= n; i++) { s += x[i]; q += x[i] * x[i] }
      mu = s / n; sdv = q / n - mu * mu > 0 ? sqrt(q / n - mu * mu) : 0; return mu }
    function ending(   g, f, i, k, n, rv, mv, av, pv, tv, lv, mu_r, sd_r, mu_m, sd_m, mu_a, mu_p, mu_t, mu_l, pr) {
      print "### At the end of each run"; print ""
      print "Each run'"'"'s last row (the budget, or where its plan ran out): mean and sd over starts. \"vs prior\" is the mean MSE over the sonar-only prior'"'"'s; \"observed per metre\" the ground the camera observed over the path flown; \"transit\" the share of the path flown over ground already seen (survey(1), transit_share); \"loops per 100 m\" the places a path crosses its own track again within three turning circles (survey(1), loops)."
      print ""
      print "| terrain | scenario | method | starts | path (m) | MSE mean | MSE sd | vs prior | mesh error mean (m) | sd (m) | observed per metre (m2/m) | transit | loops per 100 m |"
      print "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
      for (g = 1; g <= ng; g++) { split(groups[g], f, SUBSEP); n = 0; delete rv; delete mv; delete av; delete pv; delete tv; delete lv
        for (i = 1; i <= nr; i++) { split(runs[i], k, SUBSEP); if (k[1] != f[1] || k[2] != f[2] || k[3] != f[3]) continue
          if (last_v[runs[i]] == "") continue
          n++; rv[n] = last_v[runs[i]]; mv[n] = last_mesh[runs[i]]; pv[n] = last_p[runs[i]]
          av[n] = last_p[runs[i]] > 0 ? last_area[runs[i]] / last_p[runs[i]] : 0; tv[n] = last_transit[runs[i]] + 0
          lv[n] = last_p[runs[i]] > 0 ? 100 * last_loops[runs[i]] / last_p[runs[i]] : 0 }
        if (n == 0) continue
        mu_r = stats(rv, n); sd_r = sdv; mu_m = stats(mv, n); sd_m = sdv; mu_a = stats(av, n); mu_p = stats(pv, n); mu_t = stats(tv, n); mu_l = stats(lv, n)
        pr = prior_of(f[1])
        printf "| %s | %s | %s | %d | %.0f | %.4g | %.2g | %s | %.4f | %.4f | %.2f | %.0f %% | %.2f |\n", f[1], f[2], f[3], n, mu_p, mu_r, sd_r,
               pr != "" ? sprintf("%.1f %%", 100 * mu_r / pr) : "", mu_m, sd_m, mu_a, 100 * mu_t, mu_l }
      print "" }
    function table(title, levelkind,   g, f, i, k, cnt, s, q, reached, p, mu, sd, level, ts) {
      print "### " title; print ""
      print "| terrain | scenario | method | level (MSE) | starts reaching | path to reach, mean (m) | sd (m) |"
      print "|---|---|---|---|---|---|---|"
      for (g = 1; g <= ng; g++) { split(groups[g], f, SUBSEP); ts = f[1] SUBSEP f[2]
        if (levelkind == "zamboni") level = (ts in zend) ? zend[ts] : ""
        else level = prior_of(f[1]) != "" ? prior_of(f[1]) * levelkind : ""
        if (level == "") continue
        cnt = 0; reached = 0; s = 0; q = 0
        for (i = 1; i <= nr; i++) { split(runs[i], k, SUBSEP); if (k[1] != f[1] || k[2] != f[2] || k[3] != f[3]) continue
          cnt++; p = first_below(runs[i], level); if (p >= 0) { reached++; s += p; q += p * p } }
        mu = reached ? s / reached : ""; sd = reached ? sqrt(q / reached - mu * mu > 0 ? q / reached - mu * mu : 0) : ""
        printf "| %s | %s | %s | %.4g | %d of %d | %s | %s |\n", f[1], f[2], f[3], level, reached, cnt,
               reached ? sprintf("%.0f", mu) : "not reached", reached ? sprintf("%.0f", sd) : "" }
      print "" }
    END {
      # The zamboni end level per terrain and scenario: the mean of its last rows.
      for (i = 1; i <= nr; i++) { split(runs[i], k, SUBSEP); if (k[3] != "zamboni" || last_v[runs[i]] == "") continue
        ts = k[1] SUBSEP k[2]; zs[ts] += last_v[runs[i]]; zn[ts]++ }
      for (ts in zn) zend[ts] = zs[ts] / zn[ts]
      print "## Rugosity error (" rug ") by method"; print ""
      if (metric == "rugosity_site_mse") print "Over every " w " m window of the site: a window the map does not cover counts as flat ground (rugosity 1), so maps that cover different ground compare."
      else print "Over the " w " m windows the map covers: without the prior, a score of the ground each path saw, which does not compare between methods."
      print "Every map is " scoring " (survey --recon, --score-top)."
      print ""
      ending()
      print "Path to a level: mean and standard deviation over the starts that reach it; a start that never reaches it within the budget is counted in \"starts reaching\" only."
      print ""
      table("Path to 90 % of the sonar-only prior'"'"'s rugosity MSE", 0.9)
      table("Path to 80 % of the sonar-only prior'"'"'s rugosity MSE", 0.8)
      table("Path to the level zamboni reaches at the end of its budget (mean over its starts)", "zamboni") }' "$tmp/logs.csv" > "$tmp/summary.md"

# Where the time goes: per terrain, scenario and method, each stage's
# seconds summed over a run's rows (the log's *_s columns are per row; wall_s
# is the run's running total), mean over its runs.
awk -F, '
    NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; ns = split("sonar_s plan_s sense_s insert_s score_s", st, " "); next }
    { g = $c["terrain"] SUBSEP $c["scenario"] SUBSEP $c["method"]; r = g SUBSEP $c["start"]
      if (!(g in gm)) { gm[g] = 1; groups[++ng] = g }
      if (!(r in rm)) { rm[r] = 1; nruns[g]++ }
      for (j = 1; j <= ns; j++) sum[g, j] += $c[st[j]]
      if ($c["wall_s"] + 0 > wall[r]) wall[r] = $c["wall_s"] + 0 }
    END { for (r in wall) { split(r, k, SUBSEP); w[k[1] SUBSEP k[2] SUBSEP k[3]] += wall[r] }
      print "### Where the time goes"; print ""
      print "Seconds a run, mean over its runs: each stage summed over the run, and the run'"'"'s wall time (the rest is reading the terrain and the prior, and writing)."
      print ""
      print "| terrain | scenario | method | runs | wall (s) | sonar (s) | plan (s) | sense (s) | insert (s) | score (s) | score share |"
      print "|---|---|---|---|---|---|---|---|---|---|---|"
      for (g = 1; g <= ng; g++) { split(groups[g], f, SUBSEP); n = nruns[groups[g]]; tw = w[groups[g]] / n
        printf "| %s | %s | %s | %d | %.0f", f[1], f[2], f[3], n, tw
        for (j = 1; j <= ns; j++) printf " | %.1f", sum[groups[g], j] / n
        printf " | %.0f %% |\n", (tw > 0 ? 100 * sum[groups[g], ns] / n / tw : 0) }
      print "" }' "$tmp/logs.csv" >> "$tmp/summary.md"

sh "$here/figures.sh" "$dir" "$tmp/curves.csv" "$tmp"
for f in logs.csv curves.csv summary.md; do mv "$tmp/$f" "$dir/$f"; done
for f in "$tmp"/*.png; do [ -f "$f" ] && mv "$f" "$dir/"; done
echo "report: $(($(wc -l < "$dir/logs.csv") - 1)) log rows; figures and summary.md in $dir" >&2

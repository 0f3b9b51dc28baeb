#!/usr/bin/env bash
# Tests of the figure tool tools/plot/report.py, one case per CTest test:
#
#   plot_test.sh CASE
#
# The tool runs with $MRTASIM_PYTHON (default /usr/bin/python3, Debian's,
# which has python3-matplotlib) on the hand-made result directories next to
# this script (fixture/: one run of 2 allocators over 40 cycles;
# fixture_replicated/: 3 runs with aggregate.csv; fixture_sweep/: a sweep of
# 2 allocators over robots = 4, 7, 10 and transfer.range = area, all with 3
# replications, where point 4 has one finished run of auction and point 5
# none of local; fixture_claims/: a directory of `mrtasim claims`, 7 claims
# at one point with every verdict; fixture_claims_vary/: one with --vary, 3
# claims at 4 points, sensitivity.csv and readings.csv). A case prints what it saw
# and exits 1 on the first mismatch, or 77 (skipped) when matplotlib, or for
# the chromium case Chromium, is not installed. Work happens in a fresh
# temporary directory that is removed afterwards.
set -u

case_name=${1:?usage: plot_test.sh CASE}
# The work directory, fail, has and matches (run is redefined below).
# shellcheck source=../cli/harness.sh
source "$(dirname "$0")/../cli/harness.sh"
tool=$root/tools/plot/report.py
python=${MRTASIM_PYTHON:-/usr/bin/python3}
single=$here/fixture
replicated=$here/fixture_replicated
sweep=$here/fixture_sweep
claims=$here/fixture_claims
claims_vary=$here/fixture_claims_vary
# matplotlib keeps a font cache; keep it out of $HOME.
export MPLCONFIGDIR=$work/mplconfig

figures=(completed failed load transfers_time learning)
sweep_figures=(sweep_completed_window sweep_failed_window sweep_failed_1 sweep_cpu_payload
               sweep_cpu_overhead sweep_transfers_succeeded sweep_transfers_failed
               sweep_messages sweep_preemptions)

skip() {
  echo "SKIP [$case_name]: $*"
  exit 77
}

if ! "$python" -c 'import matplotlib, numpy' 2>/dev/null; then
  skip "matplotlib is not available to $python (Debian: apt-get install python3-matplotlib;" \
       "or set MRTASIM_PYTHON to a Python 3 that has it)"
fi

# run EXPECTED_EXIT ARGS...: runs the tool, output in $work/out and $work/err.
run() {
  local want=$1
  shift
  "$python" "$tool" "$@" >"$work/out" 2>"$work/err"
  local got=$?
  if [[ $got -ne $want ]]; then
    fail "'report.py $*' exited $got, expected $want"
  fi
  if grep -q "Traceback" "$work/err"; then
    fail "'report.py $*' printed a traceback"
  fi
}


# check DIR STEM...: every figure is a valid PNG and SVG, index.html is
# well-formed and references them all.
check() {
  "$python" "$here/check_output.py" "$@" >"$work/check" 2>&1 || {
    cat "$work/check" >&2
    fail "check_output.py $* found problems"
  }
  cat "$work/check"
}

# error_case DIR TEXT...: the tool fails on DIR with status 1, and its one
# error line names every TEXT.
error_case() {
  local dir=$1
  shift
  run 1 "$dir" --out "$work/error_out"
  has err "report.py: error: "
  local text
  for text in "$@"; do
    has err "$text"
  done
  echo "ok: $(head -n 1 "$work/err")"
}

case $case_name in
  single)
    # One run: the five figures and index.html, with the single-run values.
    run 0 "$single" --out "$work/a"
    has out "wrote $work/a/index.html and 5 figures"
    check "$work/a" "${figures[@]}"
    grep -qF '<th>dqn</th>' "$work/a/index.html" || fail "index.html has no row for dqn"
    grep -qF 'one run' "$work/a/index.html" || fail "index.html does not say 'one run'"
    if grep -qF '&#177;' "$work/a/index.html"; then
      fail "index.html shows confidence intervals for a single run"
    fi
    # The same input gives byte-identical files.
    run 0 "$single" --out "$work/b"
    for file in index.html "${figures[@]/%/.png}" "${figures[@]/%/.svg}"; do
      cmp -s "$work/a/$file" "$work/b/$file" || fail "$file differs between two renderings"
    done
    ;;

  replicated)
    # aggregate.csv: means and 95 % CIs; --compare adds the comparison.
    run 0 "$replicated" --compare "$single" --out "$work/a"
    has out "wrote $work/a/index.html and 6 figures"
    check "$work/a" "${figures[@]}" compare_transfers
    grep -qF '&#177;' "$work/a/index.html" || fail "index.html shows no confidence intervals"
    grep -qF 'aggregate.csv' "$work/a/index.html" || fail "index.html does not name aggregate.csv"
    grep -qF '<tr><th>runs</th><td>3' "$work/a/index.html" || fail "index.html does not say 3 runs"
    grep -qF 'id="compare"' "$work/a/index.html" || fail "index.html has no comparison section"
    grep -qF 'mean over the 3 runs in cycles_all.csv' "$work/a/index.html" \
      || fail "the curves are not averaged over the runs of cycles_all.csv"
    # Without aggregate.csv, the "aggregate" block of summary.json is used.
    mkdir "$work/block"
    cp "$replicated/summary.json" "$replicated/cycles.csv" "$work/block/"
    run 0 "$work/block"
    check "$work/block" "${figures[@]}"
    grep -qF '&#177;' "$work/block/index.html" || fail "the aggregate block gave no intervals"
    ;;

  default_out)
    # Without --out the files go into the result directory itself, and a
    # second run replaces them.
    cp -r "$single" "$work/result"
    run 0 "$work/result"
    check "$work/result" "${figures[@]}"
    run 0 "$work/result" --scenario "$root/scenarios/baseline.toml" --bin 5 --smooth 3
    check "$work/result" "${figures[@]}"
    grep -qF 'baseline.toml' "$work/result/index.html" || fail "index.html does not show --scenario"
    ;;

  errors)
    # Bad input: status 1 and a message naming the file and what is wrong,
    # never a traceback; bad options: status 2.
    error_case "$work/nowhere" "$work/nowhere" "not a directory"
    mkdir "$work/empty"
    error_case "$work/empty" "$work/empty/summary.json" "not found"
    mkdir "$work/nocycles"
    cp "$single/summary.json" "$work/nocycles/"
    error_case "$work/nocycles" "$work/nocycles/cycles.csv" "not found"

    mkdir "$work/column"
    cp "$single/summary.json" "$work/column/"
    # Drop the column transfers_failed (the 20th).
    cut -d, -f1-19,21- "$single/cycles.csv" >"$work/column/cycles.csv"
    error_case "$work/column" "$work/column/cycles.csv" "missing column 'transfers_failed'"

    mkdir "$work/number"
    cp "$single/summary.json" "$work/number/"
    sed '5s/^\([^,]*,[^,]*,[^,]*,[^,]*\),[0-9]*,/\1,lots,/' "$single/cycles.csv" \
      >"$work/number/cycles.csv"
    error_case "$work/number" "$work/number/cycles.csv:5" "'arrived'" "'lots'"

    mkdir "$work/json"
    cp "$single/cycles.csv" "$work/json/"
    head -c 200 "$single/summary.json" >"$work/json/summary.json"
    error_case "$work/json" "$work/json/summary.json" "not valid JSON"

    mkdir "$work/key"
    cp "$single/cycles.csv" "$work/key/"
    grep -v '"mem_overhead"' "$single/summary.json" \
      | sed 's/"mem_payload": \([0-9.]*\),/"mem_payload": \1/' >"$work/key/summary.json"
    error_case "$work/key" "$work/key/summary.json" "allocators.local.window.load.mem_overhead"

    mkdir "$work/aggregate"
    cp "$replicated/summary.json" "$replicated/cycles.csv" "$work/aggregate/"
    sed '1s/,ci95_high$//; 2,$s/,[^,]*$//' "$replicated/aggregate.csv" \
      >"$work/aggregate/aggregate.csv"
    error_case "$work/aggregate" "$work/aggregate/aggregate.csv" "missing column 'ci95_high'"

    mkdir "$work/metric"
    cp "$replicated/summary.json" "$replicated/cycles.csv" "$work/metric/"
    grep -v ',dqn,transfers_failed,' "$replicated/aggregate.csv" >"$work/metric/aggregate.csv"
    error_case "$work/metric" "$work/metric/aggregate.csv" "'dqn'" "'transfers_failed'"

    run 1 "$single" --compare "$work/empty" --out "$work/error_out"
    has err "$work/empty/summary.json: not found"

    run 2 "$single" --bin 0
    has err "--bin must be >= 1"
    run 2
    has err "usage: report.py"
    # Nothing was written for the failed runs.
    [[ ! -e $work/error_out ]] || [[ -z $(ls -A "$work/error_out") ]] \
      || fail "a failed run wrote into its output directory: $(ls "$work/error_out")"
    ;;

  escaping)
    # Names and messages from the result files are escaped in index.html;
    # an allocator whose run failed (summary.json "errors") is listed.
    mkdir "$work/odd"
    sed 's/"dqn"/"d<q>\&amp;n"/; s/"fixture"/"fix<b>ture<\/b>"/' "$single/summary.json" \
      | sed '$d' >"$work/odd/summary.json"
    printf '%s\n' '  ,"errors": {"broken": "plugin <crashed> & burned"}' '}' >>"$work/odd/summary.json"
    sed 's/,dqn,/,d<q>\&amp;n,/' "$single/cycles.csv" >"$work/odd/cycles.csv"
    run 0 "$work/odd"
    check "$work/odd" "${figures[@]}"
    grep -qF '<th>d&lt;q&gt;&amp;amp;n</th>' "$work/odd/index.html" \
      || fail "index.html does not escape the allocator name"
    grep -qF 'fix&lt;b&gt;ture&lt;/b&gt;' "$work/odd/index.html" \
      || fail "index.html does not escape the scenario name"
    grep -qF 'run failed: plugin &lt;crashed&gt; &amp; burned' "$work/odd/index.html" \
      || fail "index.html does not show the failed run"
    ;;

  sweep)
    # A sweep directory (sweep.toml): one figure per metric against robots,
    # a panel per transfer.range, and the completed_window table.
    run 0 "$sweep" --out "$work/a"
    has out "wrote $work/a/index.html and 10 figures"
    check "$work/a" "${sweep_figures[@]}" sweep_decision_mean_us
    page=$work/a/index.html
    for text in '<title>baseline: sweep over robots, transfer.range</title>' \
                '6 points, 3 replications each, 2 allocators (local, auction).' \
                '<tr><th>x axis</th><td>robots</td></tr>' \
                '<tr><th>panels</th><td>one per value of transfer.range</td></tr>' \
                '<th>robots</th><th>transfer.range</th><th>local</th><th>auction</th></tr>' \
                '<td class="num">114.7 <span class="ci">&#177;&#160;8.0</span></td>' \
                '332.0 <span class="ci">(n&#160;=&#160;1)</span>' \
                '&#8211; <span class="ci">(no run)</span>'; do
      grep -qF -- "$text" "$page" || fail "index.html does not contain: $text"
    done
    for stem in "${sweep_figures[@]}" sweep_decision_mean_us; do
      grep -qF "id=\"fig-$stem\"" "$page" || fail "index.html does not show $stem"
    done
    grep -qF '<code>' "$page" && fail "index.html shows a where filter, the sweep has none"
    # The same input gives byte-identical files.
    run 0 "$sweep" --out "$work/b"
    for file in index.html "${sweep_figures[@]/%/.png}" "${sweep_figures[@]/%/.svg}"; do
      cmp -s "$work/a/$file" "$work/b/$file" || fail "$file differs between two renderings"
    done
    # Untimed (decision_*_us all n = 0): no decision-time figure; a where
    # filter is shown, escaped; without --out the files go into DIR.
    cp -r "$sweep" "$work/untimed"
    sed -E 's/^(([^,]*,){5}decision_(mean|p99)_us),[0-9]+,[^,]*,[^,]*,[^,]*,[^,]*$/\1,0,,,,/' \
      "$sweep/aggregate.csv" >"$work/untimed/aggregate.csv"
    sed -i 's/^where = ""$/where = "robots > 3 \&\& transfer.range != \\"<none>\\""/' \
      "$work/untimed/sweep.toml"
    run 0 "$work/untimed"
    has out "wrote $work/untimed/index.html and 9 figures"
    check "$work/untimed" "${sweep_figures[@]}"
    [[ ! -e $work/untimed/sweep_decision_mean_us.png ]] \
      || fail "a decision-time figure for a sweep without timing"
    grep -qF 'decision_mean_us' "$work/untimed/index.html" \
      && fail "index.html mentions decision_mean_us for a sweep without timing"
    where='robots &gt; 3 &amp;&amp; transfer.range != &quot;&lt;none&gt;&quot;'
    grep -qF "; where <code>$where</code>." "$work/untimed/index.html" \
      || fail "index.html does not show the where filter, escaped"
    ;;

  sweep_x)
    # --x picks the key on the x axis (categorical here: area, all), with a
    # panel per robots; an unknown key is bad input, --x of a run directory
    # bad usage.
    run 0 "$sweep" --x transfer.range --out "$work/x"
    check "$work/x" "${sweep_figures[@]}" sweep_decision_mean_us
    grep -qF '<tr><th>x axis</th><td>transfer.range</td></tr>' "$work/x/index.html" \
      || fail "index.html does not name transfer.range as the x axis"
    grep -qF 'one panel per value of robots' "$work/x/index.html" \
      || fail "index.html does not say there is a panel per robots"
    run 0 "$sweep" --x robots --out "$work/robots"
    cmp -s "$work/x/sweep_completed_window.svg" "$work/robots/sweep_completed_window.svg" \
      && fail "--x transfer.range and --x robots drew the same figure"
    run 1 "$sweep" --x nosuch --out "$work/nosuch"
    has err "report.py: error: --x 'nosuch' is not a key of $sweep/sweep.toml"
    has err "(its keys: robots, transfer.range)"
    [[ ! -e $work/nosuch ]] || fail "--x nosuch wrote $(ls "$work/nosuch")"
    run 2 "$single" --x robots --out "$work/run"
    has err "--x is for sweep directories"
    echo "ok: $(head -n 1 "$work/err")"
    ;;

  sweep_errors)
    # A sweep directory with a broken sweep.toml or aggregate.csv: status 1
    # and a message naming the file, the line and the column or key.
    copy() { cp -r "$sweep" "$work/$1"; }
    copy mean
    sed '10s/^\(\([^,]*,\)\{6\}[0-9]*\),[0-9.]*,/\1,lots,/' "$sweep/aggregate.csv" \
      >"$work/mean/aggregate.csv"
    error_case "$work/mean" "$work/mean/aggregate.csv:10:" "column 'mean'" "'lots'"
    copy nokey
    cut -d, -f1-3,5- "$sweep/aggregate.csv" >"$work/nokey/aggregate.csv"
    error_case "$work/nokey" "$work/nokey/aggregate.csv" "missing column 'transfer.range'"
    copy order
    awk -F, -v OFS=, '{ t = $3; $3 = $4; $4 = t; print }' "$sweep/aggregate.csv" \
      >"$work/order/aggregate.csv"
    error_case "$work/order" "$work/order/aggregate.csv" "'transfer.range', 'robots'" \
      "$work/order/sweep.toml"
    copy point
    sed '20s/^baseline,0,/baseline,6,/' "$sweep/aggregate.csv" >"$work/point/aggregate.csv"
    error_case "$work/point" "$work/point/aggregate.csv:20:" "column 'point' is 6, out of range"
    copy value
    sed '60s/^baseline,1,4,/baseline,1,5,/' "$sweep/aggregate.csv" >"$work/value/aggregate.csv"
    error_case "$work/value" "$work/value/aggregate.csv:60:" "column 'robots' is '5'" \
      "point 1 of $work/value/sweep.toml has '4'"
    copy row
    grep -v '^baseline,3,7,all,auction,messages,' "$sweep/aggregate.csv" >"$work/row/aggregate.csv"
    error_case "$work/row" "$work/row/aggregate.csv" "point 3 (robots=7, transfer.range=all)" \
      "allocator 'auction'" "metric 'messages'"
    copy noaggregate
    rm "$work/noaggregate/aggregate.csv"
    error_case "$work/noaggregate" "$work/noaggregate/aggregate.csv: not found"
    copy toml
    sed -i 's/^replications = 3$/replications = /' "$work/toml/sweep.toml"
    error_case "$work/toml" "$work/toml/sweep.toml:5:" "not valid TOML"
    copy keys
    sed -i 's/^keys = .*/keys = ["robots"]/' "$work/keys/sweep.toml"
    error_case "$work/keys" "$work/keys/sweep.toml" "'points[0].values' has 2 values"
    # --compare is for run directories, either way round: bad usage.
    run 2 "$sweep" --compare "$single" --out "$work/error_out"
    has err "--compare is for run directories"
    run 2 "$single" --compare "$sweep" --out "$work/error_out"
    has err "--compare is for run directories; $sweep is a sweep directory"
    [[ ! -e $work/error_out ]] || [[ -z $(ls -A "$work/error_out") ]] \
      || fail "a failed run wrote into its output directory: $(ls "$work/error_out")"
    ;;

  claims)
    # A claims directory (claims.csv, claims.toml): the figure and a table
    # with one row per claim, every verdict, the texts escaped.
    run 0 "$claims" --out "$work/a"
    has out "wrote $work/a/index.html and 1 figure (claims; .png and .svg)"
    check "$work/a" claims
    page=$work/a/index.html
    for text in '<title>fixture: claims</title>' \
                '<tr><th>claims</th><td>7: 3 hold, 1 fails, 2 undecided, 1 invalid at point 0</td></tr>' \
                '<th>auction-most</th><td>Auction completes the most tasks in the baseline.' \
                '<td class="v-undecided">undecided</td><td><code>completed_window[auction] &gt; completed_window[local]</code></td><td class="num">0.30 [−4.90, 5.50]</td><td class="num">&gt; 0</td><td class="num">98.75' \
                '</td><td class="num">30</td><td class="num">0.88</td><td class="num">11,300</td><td></td></tr>' \
                '<th>pauction-no-p1</th>' '<td class="v-holds">holds</td>' \
                '<td class="v-fails">fails</td>' '<td class="v-invalid">invalid</td>' \
                '<td class="num">40.6 [35.2, 46.0]</td><td class="num">&gt; 3.12</td>' \
                'division by zero in replication 0 (transfers_succeeded[local] + transfers_failed[local] is 0)' \
                'With range = all, auction makes more successful transfers.' \
                'Local &quot;ties&quot; auction, if range &lt;= area &amp; all else equal' \
                'none up to 10,000,000' '<code class="expr">failed_1[pauction] == 0</code>' \
                '<tr><th>scenario range_all</th><td>file ../scenarios/baseline.toml; set transfer.range=&quot;all&quot;</td></tr>' \
                'id="fig-claims"'; do
      grep -qF -- "$text" "$page" || fail "index.html does not contain: $text"
    done
    for text in 'id="sensitivity"' 'id="verdicts"' 'this table and the figure show point 0 only'; do
      grep -qF -- "$text" "$page" && fail "index.html of a single point has: $text"
    done
    # The same input gives byte-identical files.
    run 0 "$claims" --out "$work/b"
    for file in index.html claims.png claims.svg; do
      cmp -s "$work/a/$file" "$work/b/$file" || fail "$file differs between two renderings"
    done
    # The module on its own: read_claims_csv and draw_claims_figure, from the
    # rows it reads or from csv.DictReader's, give the same figure.
    "$python" - "$root/tools/plot" "$claims/claims.csv" "$work/alone" >"$work/out" 2>"$work/err" \
      <<'PY' || fail "draw_claims_figure on its own failed"
import csv, sys
sys.path.insert(0, sys.argv[1])
sys.dont_write_bytecode = True
from mrtasim_report.claims import draw_claims_figure, read_claims_csv
rows = read_claims_csv(sys.argv[2])
assert [r.verdict for r in rows] == ["undecided", "holds", "holds", "fails", "holds", "invalid",
                                     "undecided"], rows
assert rows[6].text == 'Local "ties" auction, if range <= area & all else equal', rows[6].text
assert rows[6].replications_needed == float("inf") and rows[0].replications_needed == 11300
paths = draw_claims_figure(rows, sys.argv[3] + "_rows")
assert paths == [sys.argv[3] + "_rows.png", sys.argv[3] + "_rows.svg"], paths
with open(sys.argv[2], newline="", encoding="utf-8") as f:
    draw_claims_figure(list(csv.DictReader(f)), sys.argv[3] + "_dicts")
print("drawn")
PY
    has out "drawn"
    for ext in png svg; do
      [[ -s $work/alone_rows.$ext ]] || fail "draw_claims_figure wrote no .$ext"
      cmp -s "$work/alone_rows.$ext" "$work/alone_dicts.$ext" \
        || fail "the figure of the rows and of the dicts differ (.$ext)"
    done
    head -c 8 "$work/alone_rows.png" | grep -q PNG || fail "alone_rows.png is not a PNG"
    grep -q '<svg' "$work/alone_rows.svg" || fail "alone_rows.svg is not an SVG"
    # Without --out the files go into DIR; --compare and --x are bad usage.
    cp -r "$claims" "$work/inplace"
    run 0 "$work/inplace" --bin 5
    has err "--bin is ignored for a claims directory"
    check "$work/inplace" claims
    run 2 "$claims" --compare "$single" --out "$work/usage"
    has err "--compare is for run directories; $claims is a claims directory (it has claims.csv)"
    run 2 "$claims" --x robots --out "$work/usage"
    has err "--x is for sweep directories; $claims is a claims directory"
    run 2 "$single" --compare "$claims" --out "$work/usage"
    has err "--compare is for run directories; $claims is a claims directory"
    [[ ! -e $work/usage ]] || fail "a refused command wrote $(ls "$work/usage")"
    ;;

  claims_vary)
    # With --vary: point 0 in the figure and the first table (said so), the
    # sensitivity and readings tables, the nearest reading where every claim
    # holds (points 1 and 2 both change one choice: the first, point 1).
    run 0 "$claims_vary" --out "$work/a"
    check "$work/a" claims
    page=$work/a/index.html
    for text in 'claims.csv has 4 points; this table and the figure show point 0 only, the reference reading (transfer.at_deadline=true, pauction.valid_bids=any_branch).' \
                'Auction completes the most tasks, &amp; more than &lt;local&gt;.' \
                '<tr><th>pauction-no-p1</th><td class="v-undecided">undecided</td><td class="num">3</td><td class="num">0</td><td class="num">1</td><td class="num">0</td><td>pauction.valid_bids=above_sentinel: holds<br/>transfer.at_deadline=false: holds</td></tr>' \
                '<tr><th>auction-most</th><td class="v-holds">holds</td><td class="num">3</td><td class="num">1</td><td class="num">0</td><td class="num">0</td><td>&#8211;</td></tr>' \
                '<p class="nearest">Nearest reading under which every claim holds: point 1 (transfer.at_deadline=true, pauction.valid_bids=above_sentinel), 1 change from point 0.</p>' \
                '<tr class="nearest" title="the nearest reading where every claim holds"><td class="num">1</td><td>true</td><td>above_sentinel</td>' \
                '<td class="num">3</td><td>false</td><td>above_sentinel</td><td class="v-fails">fails</td><td class="v-holds">holds</td><td class="v-holds">holds</td></tr>'; do
      grep -qF -- "$text" "$page" || fail "index.html does not contain: $text"
    done
    [[ $(grep -c '<tr class="nearest"' "$page") -eq 1 ]] || fail "not exactly one nearest reading row"
    has_page() { grep -qF -- "$2" "$1" || fail "$1 does not contain: $2"; }
    # Fewer changes beat an earlier point: with point 1 no longer all holds,
    # point 2 (1 change) is nearer than point 3 (2 changes, now all hold).
    cp -r "$claims_vary" "$work/second"
    sed -i 's/^1,true,above_sentinel,1,3,0,0,0$/1,true,above_sentinel,1,2,1,0,0/; s/^3,false,above_sentinel,2,2,1,0,0$/3,false,above_sentinel,2,3,0,0,0/' \
      "$work/second/readings.csv"
    run 0 "$work/second"
    has_page "$work/second/index.html" 'Nearest reading under which every claim holds: point 2 (transfer.at_deadline=false, pauction.valid_bids=any_branch), 1 change from point 0.'
    # No reading where every claim holds: said plainly, with where the most hold.
    cp -r "$claims_vary" "$work/none"
    sed -i 's/^\([12],[a-z]*,[a-z_]*,1\),3,0,0,0$/\1,2,1,0,0/' "$work/none/readings.csv"
    run 0 "$work/none"
    has_page "$work/none/index.html" '<p class="nearest">No reading makes every claim hold. The most claims hold (2 of 3) at point 1 (transfer.at_deadline=true, pauction.valid_bids=above_sentinel); point 2 (transfer.at_deadline=false, pauction.valid_bids=any_branch); point 3 (transfer.at_deadline=false, pauction.valid_bids=above_sentinel).</p>'
    grep -qF '<tr class="nearest"' "$work/none/index.html" && fail "a nearest row where none holds"
    # A reference verdict that disagrees with claims.csv is warned about.
    cp -r "$claims_vary" "$work/disagree"
    sed -i 's/^auction-most,holds,/auction-most,fails,/' "$work/disagree/sensitivity.csv"
    run 0 "$work/disagree"
    has err "sensitivity.csv:2: claim 'auction-most' has the reference verdict 'fails', but point 0"
    ;;

  claims_errors)
    # A broken claims directory: status 1 and a message naming the file, the
    # line and the column; nothing written.
    copy() { cp -r "$1" "$work/$2"; }
    copy "$claims" nocolumn
    sed -i '1s/,verdict,/,/' "$work/nocolumn/claims.csv"
    error_case "$work/nocolumn" "$work/nocolumn/claims.csv:1: missing column 'verdict'"
    copy "$claims" verdict
    sed -i '3s/,holds,/,maybe,/' "$work/verdict/claims.csv"
    error_case "$work/verdict" "$work/verdict/claims.csv:3: column 'verdict' is 'maybe'," \
      "not one of holds, fails, undecided, invalid"
    copy "$claims" number
    sed -i '4s/,<,-3.2,/,<,lots,/' "$work/number/claims.csv"
    error_case "$work/number" "$work/number/claims.csv:4: column 'estimate' is not a number: 'lots'"
    copy "$claims" empty
    sed -i '5s/,0.9916666666666667,/,,/' "$work/empty/claims.csv"
    error_case "$work/empty" "$work/empty/claims.csv:5: column 'level' is not a number: ''"
    copy "$claims" needed
    sed -i '2s/,11300,/,many,/' "$work/needed/claims.csv"
    error_case "$work/needed" "$work/needed/claims.csv:2: column 'replications_needed' is 'many'"
    copy "$claims" count
    sed -i '2s/,undecided,30,/,undecided,3.5,/' "$work/count/claims.csv"
    error_case "$work/count" "$work/count/claims.csv:2: column 'n' is not a count: '3.5'"
    copy "$claims" relation
    sed -i '4s/,<,-3.2,/,=<,-3.2,/' "$work/relation/claims.csv"
    error_case "$work/relation" "$work/relation/claims.csv:4: column 'relation' is '=<'"
    copy "$claims" twice
    sed -n '2p' "$claims/claims.csv" >>"$work/twice/claims.csv"
    error_case "$work/twice" \
      "$work/twice/claims.csv:9: a second row for point 0, claim 'auction-most' (the first is line 2)"
    copy "$claims" fields
    sed -i '3s/,,,P-Auction/,,P-Auction/' "$work/fields/claims.csv"
    error_case "$work/fields" "$work/fields/claims.csv:3: 14 fields, the header has 15"
    copy "$claims" nocsv
    rm "$work/nocsv/claims.csv"
    error_case "$work/nocsv" "$work/nocsv/claims.csv: not found"
    copy "$claims" toml
    sed -i 's/^confidence = 0.95$/confidence = /' "$work/toml/claims.toml"
    error_case "$work/toml" "$work/toml/claims.toml:8:" "not valid TOML"
    copy "$claims_vary" point
    sed -i '6s/^1,true,above_sentinel,/1,false,above_sentinel,/' "$work/point/claims.csv"
    error_case "$work/point" "$work/point/claims.csv:6: column 'transfer.at_deadline' is 'false'," \
      "but point 1 has 'true' on line 5"
    copy "$claims_vary" sensitivity
    sed -i 's/^pauction-no-p1,undecided,/pauction-no-p1,unsure,/' "$work/sensitivity/sensitivity.csv"
    error_case "$work/sensitivity" \
      "$work/sensitivity/sensitivity.csv:3: column 'reference' is 'unsure'"
    copy "$claims_vary" unknown
    sed -i 's/^auction-most,/auction-least,/' "$work/unknown/sensitivity.csv"
    error_case "$work/unknown" "$work/unknown/sensitivity.csv:2: column 'claim' is" \
      "'auction-least', which is not a claim of claims.csv"
    copy "$claims_vary" readings
    sed -i '1s/^point,transfer.at_deadline,pauction.valid_bids,/point,pauction.valid_bids,transfer.at_deadline,/' \
      "$work/readings/readings.csv"
    error_case "$work/readings" \
      "$work/readings/readings.csv:1: the key columns (between 'point' and 'changes')"
    copy "$claims_vary" holds
    sed -i '3s/,3,0,0,0$/,three,0,0,0/' "$work/holds/readings.csv"
    error_case "$work/holds" "$work/holds/readings.csv:3: column 'holds' is not a count: 'three'"
    [[ ! -e $work/error_out ]] || [[ -z $(ls -A "$work/error_out") ]] \
      || fail "a failed run wrote into its output directory: $(ls "$work/error_out")"
    ;;

  chromium)
    # index.html in headless Chromium: no console error, every image (the
    # PNGs shown and the SVGs linked) loads, the DOM has every figure.
    chromium=${CHROMIUM:-}
    if [[ -z $chromium ]]; then
      for candidate in chromium chromium-browser; do
        if command -v "$candidate" >/dev/null 2>&1; then
          chromium=$(command -v "$candidate")
          break
        fi
      done
    fi
    [[ -n $chromium ]] || skip "Chromium is not installed (Debian: apt-get install chromium)"
    run 0 "$replicated" --compare "$single" --out "$work/page"
    all=("${figures[@]}" compare_transfers)
    # A copy of the page that also loads the SVGs and reports, after the
    # load event, how many images loaded (a missing image logs nothing).
    "$python" - "$work/page" <<'EOF' || fail "cannot write the probe page"
import re, sys
directory = sys.argv[1]
with open(f"{directory}/index.html", encoding="utf-8") as f:
    page = f.read()
stems = re.findall(r'<img src="([^"]+)\.png"', page)
probe = "".join(f'<img class="probe" src="{s}.svg" alt=""/>' for s in stems)
probe += """<script>
window.addEventListener("load", function () {
  var images = Array.prototype.slice.call(document.images), ok = 0;
  images.forEach(function (image) {
    if (image.complete && image.naturalWidth > 0) { ok++; }
    else { console.error("image failed to load: " + image.getAttribute("src")); }
  });
  document.body.setAttribute("data-images-ok", ok + "/" + images.length);
});
</script>"""
with open(f"{directory}/probe.html", "w", encoding="utf-8") as f:
    f.write(page.replace("</body>", probe + "</body>"))
EOF
    browse() {
      local profile
      profile=$(mktemp -d "$work/profile.XXXXXX")
      timeout 120 "$chromium" --headless --no-sandbox --disable-gpu --disable-quic \
        --no-first-run --disable-background-networking --disable-component-update \
        --disable-sync --user-data-dir="$profile" --enable-logging=stderr --v=0 "$@"
    }
    for page in index.html probe.html; do
      browse --dump-dom "file://$work/page/$page" >"$work/out" 2>"$work/err" \
        || fail "chromium exited $? on $page"
      if grep -E "CONSOLE|Uncaught" "$work/err" >"$work/console"; then
        cat "$work/console" >&2
        fail "console messages while loading $page"
      fi
      for stem in "${all[@]}"; do
        grep -qF "src=\"$stem.png\"" "$work/out" || fail "the DOM of $page has no $stem.png"
        grep -qF "href=\"$stem.svg\"" "$work/out" || fail "the DOM of $page has no $stem.svg"
      done
    done
    want="data-images-ok=\"$((2 * ${#all[@]}))/$((2 * ${#all[@]}))\""
    grep -qF "$want" "$work/out" \
      || fail "not every image loaded: $(grep -o 'data-images-ok="[^"]*"' "$work/out")"
    browse --window-size=1200,3000 --screenshot="$work/page/screenshot.png" \
      "file://$work/page/index.html" >"$work/out" 2>"$work/err" \
      || fail "chromium --screenshot exited $?"
    [[ -s $work/page/screenshot.png ]] || fail "no screenshot"
    # The page of a claims directory loads the same way.
    run 0 "$claims_vary" --out "$work/claims"
    browse --dump-dom "file://$work/claims/index.html" >"$work/out" 2>"$work/err" \
      || fail "chromium exited $? on the claims page"
    if grep -E "CONSOLE|Uncaught" "$work/err" >"$work/console"; then
      cat "$work/console" >&2
      fail "console messages while loading the claims page"
    fi
    grep -qF 'src="claims.png"' "$work/out" || fail "the DOM of the claims page has no claims.png"
    grep -qF '<tr class="nearest"' "$work/out" || fail "the DOM of the claims page has no nearest row"
    echo "ok: chromium loaded index.html with ${#all[@]} figures, no console message, $want"
    ;;

  *)
    echo "plot_test.sh: unknown case '$case_name'" >&2
    exit 2
    ;;
esac
echo "PASS [$case_name]"

#!/usr/bin/env bash
# The report links a runner tune page (report.search_page): a rerun of the
# finished ci run names, in report-input/run.json, the page given by the key
# (its href from the report folder as `realpath --relative-to` computes it),
# one that is not there (exists false), and by default the run folder's own
# tune/index.html, which it links only when it exists.
#   report-links-search-page.sh RUNNER MANIFEST RUN_DIR WORK_DIR
set -euo pipefail
[ $# -eq 4 ] || { echo "usage: report-links-search-page.sh RUNNER MANIFEST RUN_DIR WORK_DIR" >&2; exit 2; }
runner=$1 manifest=$2 run=$3 work=$4
rm -rf "$work" && mkdir -p "$work/search"
echo '<!doctype html><title>runner tune</title>' > "$work/search/index.html"
page() { python3 -c 'import json,sys; print(json.dumps(json.load(open(sys.argv[1])).get("search_page")))' "$run/report-input/run.json"; }
rerun() { "$runner" run "$manifest" --out "$run" --plain "$@" > "$work/rerun.log" 2>&1 || { cat "$work/rerun.log"; exit 1; }; }
fail() { echo "FAIL: $*" >&2; exit 1; }

rerun --set "report.search_page=\"$work/search/index.html\""
want="{\"exists\": true, \"href\": \"$(realpath --relative-to="$run/report" "$work/search/index.html")\"}"
[ "$(page)" = "$want" ] || fail "search_page is $(page), expected $want"
grep -q "id=\"search-page\">hyperparameter search (runner tune): <a href=\"$(realpath --relative-to="$run/report" "$work/search/index.html")\">" "$run/report/index.html" ||
  fail "the report does not link the page"

rerun --set "report.search_page=\"$work/none/index.html\""
[ "$(page)" = "{\"exists\": false, \"href\": \"$(realpath -m --relative-to="$run/report" "$work/none/index.html")\"}" ] ||
  fail "a missing page gave $(page)"

rerun
[ "$(page)" = "null" ] || fail "without a search in the run folder, search_page is $(page)"
trap 'rm -rf "$run/tune"' EXIT
mkdir -p "$run/tune" && cp "$work/search/index.html" "$run/tune/index.html"
rerun
[ "$(page)" = '{"exists": true, "href": "../tune/index.html"}' ] || fail "the run folder's own search gave $(page)"
echo "ok: the report links the search page"

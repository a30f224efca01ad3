# JUnit XML for the shell tests, to be sourced.
#   junit_esc                     XML-escapes stdin (& < > ")
#   junit_fail XML SUITE CASE MESSAGE [DETAIL]
#                                 writes a one-case suite whose case failed with MESSAGE (and
#                                 DETAIL as the failure's text), says so on stderr, exits 1
junit_esc() { sed -e 's/&/\&amp;/g' -e 's/</\&lt;/g' -e 's/>/\&gt;/g' -e 's/"/\&quot;/g'; }
junit_fail() {
  local xml=$1 suite=$2 case_name=$3 msg=$4 detail=${5:-}
  mkdir -p "$(dirname "$xml")"
  printf '<?xml version="1.0"?>\n<testsuite name="%s" tests="1" failures="1" errors="0"><testcase classname="%s" name="%s"><failure message="%s">%s</failure></testcase></testsuite>\n' \
    "$suite" "$suite" "$case_name" "$(printf '%s' "$msg" | junit_esc)" "$(printf '%s' "$detail" | junit_esc)" > "$xml"
  echo "$suite: FAIL: $msg" >&2
  exit 1
}

#!/usr/bin/env bash
# The test maps are the upstream bytes: every file below tests/data/maps (and the bundled depot
# in maps/default) must be listed in tests/data/maps/SOURCES.md with its sha256, match it, and
# stay below 4 MiB (the repository's limit per file).
#   check_test_data.sh SOURCE_DIR
set -euo pipefail
cd "$1/tests/data/maps"
# Table rows: | `path` | bytes | `sha256` |  ->  "sha256  path" for sha256sum -c.
listed=$(sed -nE 's/^\| `([^`]+)` \| [0-9,]+ \| `([0-9a-f]{64})` \|$/\2  \1/p' SOURCES.md |
         sed -E 's#  maps/default/#  ../../../maps/default/#')
[[ -n "$listed" ]] || { echo "no checksums found in SOURCES.md"; exit 1; }
sha256sum --check --quiet <<< "$listed"
status=0
while IFS= read -r f; do
  if ! grep -qxF "$f" <<< "$(awk '{print $2}' <<< "$listed")"; then
    echo "$f is not listed in SOURCES.md"
    status=1
  fi
done < <(find . -mindepth 2 -type f | sed 's#^\./##' | sort;
         find ../../../maps/default -type f ! -name SOURCE.md | sort)
if big=$(find . ../../../maps/default -type f -size +4M) && [[ -n "$big" ]]; then
  echo "larger than 4 MiB: $big"
  status=1
fi
((status == 0)) && echo "test maps: $(wc -l <<< "$listed") files match SOURCES.md"
exit $status

#!/usr/bin/env bash
# Adds simdkalman to the shared peer venv, for bank_peers.py. Idempotent; creates nothing else.
# Usage: bash benches/peers/setup.sh     (after bash ../shared/peers/setup.sh, which builds the venv)
# Work folder: $PEERS_WORK (default ~/.cache/vesta-peers), as in the shared kit.
set -euo pipefail
work=${PEERS_WORK:-$HOME/.cache/vesta-peers}
if [ ! -x "$work/venv/bin/python" ]; then
  echo "error: no peer venv at $work/venv; run 'bash ../shared/peers/setup.sh' first" >&2
  exit 1
fi
if ! "$work/venv/bin/python" -c "import simdkalman" 2>/dev/null; then
  "$work/venv/bin/pip" install -q simdkalman==1.0.4
fi
echo "simdkalman ready in $work/venv"

#!/usr/bin/env bash
# Rebuild the shipped networks from their plain sources (netconvert from the eclipse-sumo wheel).
set -euo pipefail
cd "$(dirname "$0")"
for name in lane_change merge_braking platoon highway straight_road; do
    netconvert --node-files "$name.nod.xml" --edge-files "$name.edg.xml" \
        --output-file "$name.net.xml" --no-turnarounds true --output.street-names false
done

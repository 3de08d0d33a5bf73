#!/usr/bin/env bash
# A truncated PNG at frame 30: the run fails with one line on the console naming the file, and
# nothing made before it is lost: map.pb is assembled and the five files hold frames 0-29,
# byte-identical to a run of just those 30 frames.
set -euo pipefail
source "$(dirname "$0")/deploy_lib.sh"

BAD=30
deploy_require_pipeline
deploy_tmpdir bad_frame
WORK="$DEPLOY_TMP"
CLIP="$(deploy_clip)"

deploy_log "reference: the first $BAD frames"
deploy_reference_run "$WORK/ref" "$BAD" 67

deploy_log "the clip with frame $BAD cut short"
mkdir -p "$WORK/clip/image_l" "$WORK/clip/image_r"
cp "$CLIP/calib.txt" "$CLIP/poses.txt" "$WORK/clip/"
for side in image_l image_r; do
  for f in "$CLIP/$side"/*.png; do ln -s "$f" "$WORK/clip/$side/"; done
done
bad_png="$WORK/clip/image_l/$(printf %06d $BAD).png"
rm "$bad_png"
head -c 2000 "$CLIP/image_l/$(printf %06d $BAD).png" > "$bad_png"
rc=0
"$COGMAP_BIN_DIR/cogmap" run --dataset "$WORK/clip" --out "$WORK/bad" --domain 67 \
  --config "$COGMAP_SOURCE_DIR/config/default.yaml" --no-report > "$WORK/bad.log" 2>&1 || rc=$?
[[ $rc -eq 1 ]] || deploy_fail "exit $rc, expected 1: $(tail -3 "$WORK/bad.log")"
grep -q "player stopped: .*$(printf %06d $BAD).png" "$WORK/bad.log" ||
  deploy_fail "the console does not name the bad file: $(tail -3 "$WORK/bad.log")"
[[ -s "$WORK/bad/map.pb" ]] || deploy_fail "no map.pb: the map built before the bad frame is lost"
for f in "${DEPLOY_OUTPUTS[@]}"; do
  cmp -s "$WORK/ref/$f" "$WORK/bad/$f" || deploy_fail "$f differs from a run of the first $BAD frames"
done
deploy_log "PASS: $(grep -m1 'player stopped' "$WORK/bad.log"); map.pb and frames 0-$((BAD - 1)) kept"

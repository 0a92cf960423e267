#!/usr/bin/env bash
# viz_movie: analysis/plot_movie.py writes an MP4 (ffmpeg) and a GIF (Pillow) holding one
# picture per frame of the trajectory, and refuses an unknown movie type.
#   check_movie.sh SOURCE_DIR DIR   (DIR from make_runs.sh)
set -uo pipefail
SRC=$1; DIR=$2
PY=/usr/bin/python3
fail() { echo "check_movie.sh: FAIL: $*" >&2; exit 1; }
command -v ffprobe >/dev/null || fail "ffprobe not found (Debian ffmpeg; scripts/setup.sh installs it)"
cd "$DIR" || fail "no directory $DIR"
rm -f movie2d.mp4 movie3d.gif
T=$($PY -c "import h5py; print(h5py.File('r2.h5','r')['/particles/all/position/value'].shape[0])") || fail "cannot read r2.h5"
$PY "$SRC/analysis/plot_movie.py" r2.h5 -o movie2d.mp4 --analysis synthetic_analysis.h5 --contacts --arrows || fail "plot_movie.py (2D, mp4) failed"
$PY "$SRC/analysis/plot_movie.py" r3.h5 -o movie3d.gif --every 2 || fail "plot_movie.py (3D, gif) failed"
n=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames,codec_name -of csv=p=0 movie2d.mp4)
echo "movie2d.mp4: $(stat -c %s movie2d.mp4) bytes, codec,frames = $n (trajectory: $T frames)"
[ "$n" = "h264,$T" ] || fail "movie2d.mp4 holds '$n', expected h264 with $T frames"
g=$($PY -c "from PIL import Image; im = Image.open('movie3d.gif'); print(im.format, im.n_frames, *im.size)") || fail "movie3d.gif is not readable"
echo "movie3d.gif: $(stat -c %s movie3d.gif) bytes, format frames width height = $g"
want=$(( (T + 1) / 2 ))
set -- $g
[ "$1" = GIF ] && [ "$2" = "$want" ] && [ "$3" -ge 200 ] && [ "$4" -ge 100 ] || fail "movie3d.gif: '$g', expected a GIF of $want frames"
out=$($PY "$SRC/analysis/plot_movie.py" r2.h5 -o movie.avi 2>&1); rc=$?
[ $rc -eq 2 ] && echo "$out" | grep -q "unknown movie type" || fail "plot_movie.py -o movie.avi: rc $rc, '$out' (expected rc 2 and 'unknown movie type')"
echo "check_movie.sh: all checks passed"

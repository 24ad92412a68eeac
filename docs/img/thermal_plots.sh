#!/bin/sh
# Draw the thermal plots of docs/validation.md from the Markdown tables that
# `thaw bench thermal --cube` prints (the melt-time plot from its "surface"
# table; --only surface prints it alone).  Needs gnuplot (apt-get install
# gnuplot-nox); nothing in the build or the tests does.
#
#   build/src/thermal/thermal_bench --cube > /tmp/bench.md
#   sh docs/img/thermal_plots.sh /tmp/bench.md docs/img
set -eu
bench=$1
out=${2:-.}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Rows of the table under the "### <title>" heading: cells split on '|'.
section() {
	awk -F'|' -v want="$1" '
		/^### / { on = index($0, want) > 0; next }
		on && /^\| *[-0-9.]/ { line = ""; for (i = 2; i < NF; i++) { gsub(/ /, "", $i); line = line " " $i }; print line }
	' "$bench"
}

section "Slab profile" >"$tmp/profile"
section "error against time step" >"$tmp/dt"
section "Time per step" >"$tmp/timing"
section "Melt time" | sed 's/%//' >"$tmp/cube"
# the two energy-balance estimates from the sentence under that table
set -- $(sed -n 's/.*constant area, [^=]*= \([0-9]*\) s; area shrinking[^=]*= \([0-9]*\) s.*/\1 \2/p' "$bench")
lo=${1:-0}
hi=${2:-0}
# resolution rows start with the model name, so take them by name
awk -F'|' '/^### /{on=index($0,"error against resolution")>0; next}
	on && /^\| [a-z]/ {n=$2; gsub(/^ +| +$/,"",n); gsub(/ /,"_",n); print n, $3, $6, $7}' "$bench" >"$tmp/res"

# melt-time rows: body (spaces as _), N, then the six errors in % (surface:
# half, 90 %, all; faces: the same); the order rows are left out
awk -F'|' '/^### /{on=index($0,"melt time against resolution")>0; next}
	on && $3 ~ /^ *[0-9]+ *$/ {n=$2; gsub(/^ +| +$/,"",n); gsub(/ /,"_",n); line=n " " $3
	for (i = 5; i <= 10; i++) { v = $i; gsub(/[ %+]/, "", v); line = line " " v }; print line}' "$bench" >"$tmp/melt"

# The melt-time plot alone when the file has only that table (--only surface).
if [ -s "$tmp/melt" ]; then
gnuplot <<EOF
set terminal pngcairo size 900,600 font ",11"
set grid
set output "$out/thermal_melt.png"
set title "Bodies melting in air: time until the last particle is gone, against r0 / v"
set logscale xy
set xlabel "particles across"
set ylabel "|melt time error|"
set format y "%g %%"
set xrange [6:80]
set yrange [0.1:100]
set key outside right
plot "< grep '^sphere' $tmp/melt" u 2:(abs(\$5)) w lp pt 7 lw 2 t "sphere, surface", \
     "< grep '^cube_at_30' $tmp/melt" u 2:(abs(\$5)) w lp pt 5 lw 2 t "cube at 30°, surface", \
     "< grep '^cube_at_45' $tmp/melt" u 2:(abs(\$5)) w lp pt 9 lw 2 t "cube at 45°, surface", \
     "< grep '^sphere' $tmp/melt" u 2:(abs(\$8)) w lp pt 6 dt 2 t "sphere, faces", \
     "< grep '^cube_at_30' $tmp/melt" u 2:(abs(\$8)) w lp pt 4 dt 2 t "cube at 30°, faces", \
     "< grep '^cube_at_45' $tmp/melt" u 2:(abs(\$8)) w lp pt 8 dt 2 t "cube at 45°, faces", \
     3 w l dt 3 lc rgb "gray" t "the issue's 3 %", \
     100.0 * 8 / x dt 2 lc rgb "black" t "slope -1"
EOF
fi
[ -s "$tmp/timing" ] || exit 0

gnuplot <<EOF
set terminal pngcairo size 900,600 font ",11"
set grid

set output "$out/thermal_convergence.png"
set title "Slab against the erf solution: L2 error against resolution"
set logscale xy
set xlabel "particles per diffusion length delta = 2 sqrt(alpha t)"
set ylabel "L2 error / |T0 - Ts|"
set key outside right
plot "< grep '^sph,_r_e_=_sqrt' $tmp/res" u 2:3 w lp pt 7 lw 2 t "sph, r_e = sqrt(2) h (default)", \
     "< grep '^thesis,_r_e_=_2h_(default)' $tmp/res" u 2:3 w lp pt 5 lw 2 t "thesis, r_e = 2h", \
     "< grep '^thesis,_r_e_=_2h,_3' $tmp/res" u 2:3 w lp pt 4 t "thesis, r_e = 2h, 3x3 section", \
     "< grep '^thesis,_r_e_=_1.2h' $tmp/res" u 2:3 w lp pt 9 t "thesis, r_e = 1.2h", \
     "< grep '^sph,_r_e_=_2h' $tmp/res" u 2:3 w lp pt 6 t "sph, r_e = 2h, 3x3 section", \
     1.577e-3 * (x / 4.0)**-2 dt 2 lc rgb "gray" t "slope -2"

unset logscale
set output "$out/thermal_profile.png"
set title "Slab at 8 particles per delta, t = 3.45 s"
set xlabel "x (mm)"
set ylabel "T - 273.15 K"
set key inside right top
plot "$tmp/profile" u 1:2 w l lw 3 lc rgb "black" t "erf solution", \
     "" u 1:3 w p pt 7 t "sph (default)", \
     "" u 1:4 w p pt 5 t "thesis, r_e = 2h", \
     "" u 1:5 w p pt 9 t "thesis, r_e = 1.2h"

set output "$out/thermal_dt.png"
set title "Slab at 16 particles per delta: error against time step"
set logscale x
set xlabel "requested dt / explicit stability limit"
set ylabel "L2 error / |T0 - Ts|"
set arrow from 1, graph 0 to 1, graph 1 nohead dt 2
set label "limit: solver substeps beyond" at 1.1, graph 0.9
plot "$tmp/dt" u 1:4 w lp pt 7 lw 2 t "C twin (CL identical)"
unset arrow
unset label

set output "$out/thermal_timing.png"
set title "Time per step against particle count"
set logscale xy
set xlabel "particles"
set ylabel "ms per step"
set key inside left top
plot "< awk '\$2==\"C\"' $tmp/timing" u 1:3 w lp pt 7 t "C, air", \
     "" u 1:4 w lp pt 7 t "C, air + sph", \
     "" u 1:5 w lp pt 7 t "C, + photons", \
     "" u 1:6 w lp pt 7 t "C, thesis 2h + photons", \
     "< awk '\$2==\"CL\"' $tmp/timing" u 1:3 w lp pt 4 t "CL, air", \
     "" u 1:4 w lp pt 4 t "CL, air + sph", \
     "" u 1:5 w lp pt 4 t "CL, + photons", \
     "" u 1:6 w lp pt 4 t "CL, thesis 2h + photons", \
     2.4e-5 * x dt 2 lc rgb "gray" t "linear"

unset logscale
unset logscale
set output "$out/thermal_cube.png"
set title "Default cube scene: ice left against time"
set xlabel "simulated time (s)"
set ylabel "particles left (%)"
set yrange [0:100]
set xrange [0:1.1 * $hi + 1]
set key inside right center
set arrow from $lo, 0 to $lo, 100 nohead dt 2 lc rgb "gray"
set arrow from $hi, 0 to $hi, 100 nohead dt 2 lc rgb "gray"
set label "estimate, constant area" at $lo, 95 offset 0.5, 0
set label "estimate, shrinking area" at $hi, 95 right offset -0.5, 0
plot "< (echo 0 100; cat $tmp/cube)" u 1:2 w lp pt 7 lw 2 t "simulation"
EOF

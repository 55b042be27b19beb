#!/bin/bash
# The measurements of issue 23 (one run each, in sequence): the default command at gamma 1e5, the bench, the table.
cd "$(dirname "$0")/../.."
export PYTHONPATH=$PWD
OUT=research/i23
uptime > $OUT/final_load.txt
/usr/bin/time -v python -m shellbuckle barrier --method saddle --gamma 1e5 --p-ratio 0.6 --export $OUT/saddle_default_g1e5.vtk > $OUT/final_barrier_default.txt 2> $OUT/final_barrier_default.err
uptime >> $OUT/final_load.txt
python -m shellbuckle bench shell3d --frequencies '' --saddle 33 --json > $OUT/final_bench_saddle.txt 2>&1
uptime >> $OUT/final_load.txt
python -m shellbuckle accuracy --saddle --no-progress > $OUT/final_accuracy_saddle.txt 2>&1
uptime >> $OUT/final_load.txt

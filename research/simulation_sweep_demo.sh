# the sweep demonstration: start, kill it (SIGKILL) 40 s in, resume
cd "$(dirname "$0")/.." && export PYTHONPATH=$PWD SHELLBUCKLE_MESH_PC0_STORE=$PWD/docs/data/sim_mesh_pc0.json
rm -f /tmp/d_sweep.csv*
date -u +%s.%N > /tmp/d_sweep_t0
nice -n 10 python -m shellbuckle sweep docs/data/sim_sweep.toml --out /tmp/d_sweep.csv --workers 1 --no-progress > /tmp/d_sweep1.log 2>&1 &
pid=$!
sleep 40; kill -KILL $pid
wait $pid; echo "first run rc=$?" >> /tmp/d_sweep1.log
date -u +%s.%N > /tmp/d_sweep_t1
grep -c ',simulation,' /tmp/d_sweep.csv >> /tmp/d_sweep1.log
nice -n 10 python -m shellbuckle sweep docs/data/sim_sweep.toml --out /tmp/d_sweep.csv --workers 1 --resume --no-progress > /tmp/d_sweep2.log 2>&1
echo "resume rc=$?" >> /tmp/d_sweep2.log
date -u +%s.%N > /tmp/d_sweep_t2

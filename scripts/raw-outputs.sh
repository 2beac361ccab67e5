# Sourced by scripts/results.sh and scripts/analyse.sh: the committed raw-output folders they
# fill run by run, resumably.

# raw_outputs_for RAW STAMP: keeps RAW when RAW/model.sha256 holds STAMP (the model file's hash and
# the settings the outputs depend on); otherwise empties it and records STAMP, so another model or
# setting starts afresh.
raw_outputs_for() {
  if [ "$(cat "$1/model.sha256" 2>/dev/null)" != "$2" ]; then
    rm -rf "$1"
    mkdir -p "$1"
    echo "$2" > "$1/model.sha256"
  fi
}

# results_stamp MODEL QUICK DECODER: scripts/results.sh's stamp of its outputs (the model file's
# hash, --quick as 0 or 1, the decoder), by which scripts/analyse.sh recognises them too.
results_stamp() {
  echo "$(sha256sum "$1" | cut -d' ' -f1) quick=$2 decoder=$3"
}

# record_machine DIR: DIR/machine.txt, the CPU, cores and time a run finished at.
record_machine() {
  echo "$(lscpu | sed -n 's/^Model name: *//p' | head -1), $(nproc) cores, $(date -u '+%Y-%m-%d %H:%M UTC')" > "$1/machine.txt"
}

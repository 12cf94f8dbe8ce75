# Sourced by the benchmark scripts: `own_out OUT NAME` makes OUT this script's own folder. A
# non-empty OUT without the script's marker (.occnl-NAME) holds someone else's files: refused, with
# nothing written.
own_out() {
    local out=$1 name=$2
    if [[ -d $out && -n $(ls -A "$out") && ! -f $out/.occnl-$name ]]; then
        echo "$(basename "$0"): $out holds files this script did not write; choose another OUT" >&2
        exit 1
    fi
    mkdir -p "$out"
    touch "$out/.occnl-$name"
}

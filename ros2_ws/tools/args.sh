# Argument checks shared by the node scripts (sourced, not run). Each check exits 2 with a
# message naming the script, the option and the value, before anything starts.
#   value_of SCRIPT OPTION "$@"         the option's value, or exit 2 if it has none
#   need_uint SCRIPT OPTION VALUE        a non-negative integer in decimal digits (1x: refused)
#   need_count SCRIPT OPTION VALUE       an integer of at least 1
#   need_seconds SCRIPT OPTION VALUE MIN a decimal number of seconds >= MIN (0 or a tiny epsilon)
#   need_one_of SCRIPT OPTION VALUE A B  one of the listed words
#   as_double VALUE                      the value as a ROS double parameter literal (2 -> 2.0)
#   need_key_file SCRIPT FILE            a mission key file that exists and only its owner can read
#   need_domain SCRIPT OPTION VALUE      a ROS domain id, 0..232
#   need_name SCRIPT OPTION VALUE        a ROS name token: a letter, then letters, digits, _
#   absolute PATH                        PATH made absolute (nodes may run from another folder)

value_of() {
  local script="$1" option="$2"; shift 2
  if [ $# -lt 2 ] || [ -z "$2" ] || [ "${2#--}" != "$2" ]; then
    echo "$script: $option needs a value (see --help)" >&2; exit 2
  fi
  printf '%s' "$2"
}

need_uint() {
  case "$3" in
    ''|*[!0-9]*) echo "$1: $2 must be a non-negative integer, got '$3'" >&2; exit 2 ;;
  esac
  if [ "${#3}" -gt 18 ]; then echo "$1: $2 is too large: '$3'" >&2; exit 2; fi
}

# A seed: what the nodes' seed parameters take (0 .. 2^31 - 1).
need_seed() {
  need_uint "$1" "$2" "$3"
  if [ "${#3}" -gt 10 ] || [ "$((10#$3))" -gt 2147483647 ]; then
    echo "$1: $2 must be at most 2147483647 (2^31 - 1), got '$3'" >&2; exit 2
  fi
}

need_count() {
  need_uint "$@"
  if [ "$((10#$3))" -lt 1 ]; then echo "$1: $2 must be at least 1, got '$3'" >&2; exit 2; fi
}

need_seconds() {
  local script="$1" option="$2" value="$3" min="$4"
  if ! [[ "$value" =~ ^[0-9]+([.][0-9]*)?$|^[.][0-9]+$ ]]; then
    echo "$script: $option must be a number of seconds, got '$value'" >&2; exit 2
  fi
  if ! awk -v v="$value" -v m="$min" 'BEGIN { exit !(v + 0 >= m + 0) }'; then
    if [ "$min" = 0 ]; then echo "$script: $option must be at least 0, got '$value'" >&2
    else echo "$script: $option must be more than 0, got '$value'" >&2; fi
    exit 2
  fi
}

need_one_of() {
  local script="$1" option="$2" value="$3"; shift 3
  local word
  for word in "$@"; do [ "$value" = "$word" ] && return 0; done
  echo "$script: $option must be one of: $*; got '$value'" >&2; exit 2
}

as_double() {
  case "$1" in *.*) printf '%s' "$1" ;; *) printf '%s.0' "$1" ;; esac
}

need_key_file() {
  if [ ! -f "$2" ]; then echo "$1: --key-file: no such file '$2'" >&2; exit 2; fi
  if [ -n "$(find "$2" -maxdepth 0 -perm /077 2>/dev/null)" ]; then
    echo "$1: --key-file: '$2' is readable by others; chmod 600 it" >&2; exit 2
  fi
}

absolute() {
  printf '%s/%s' "$(cd "$(dirname "$1")" && pwd)" "$(basename "$1")"
}

need_domain() {
  need_uint "$1" "$2" "$3"
  if [ "$((10#$3))" -gt 232 ]; then echo "$1: $2 must be a ROS domain id, 0..232, got '$3'" >&2; exit 2; fi
}

need_name() {
  case "$3" in
    [A-Za-z]*) ;;
    *) echo "$1: $2 must start with a letter (a ROS name), got '$3'" >&2; exit 2 ;;
  esac
  case "$3" in
    *[!A-Za-z0-9_]*) echo "$1: $2 may hold only letters, digits and _ (a ROS name), got '$3'" >&2; exit 2 ;;
  esac
}

need_port() {
  need_uint "$1" "$2" "$3"
  if [ "$((10#$3))" -gt 65535 ]; then echo "$1: $2 must be a TCP port, 0..65535, got '$3'" >&2; exit 2; fi
}

# UAVs per process for `--uavs-per-process auto` with N UAVs: the layout that measured fastest
# on this machine's kind (tests/bench/results/layouts.md): the UAVs spread over as many
# processes as there are cores, beside the world's.
auto_uavs_per_process() {
  local n="$1" cores
  cores="$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc 2>/dev/null || echo 1)"  # not OpenMP's thread cap
  [ "$cores" -ge 1 ] || cores=1
  local processes=$(( n < cores ? n : cores ))
  echo $(( (n + processes - 1) / processes ))
}

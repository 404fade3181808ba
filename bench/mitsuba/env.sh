# Sourced by setup.sh and the benchmark's Mitsuba runs: where Dr.Jit finds LLVM 19.
_here=$(cd "$(dirname "${BASH_SOURCE:-$0}")" 2>/dev/null && pwd)
[ -f "$_here/setup.sh" ] || _here=bench/mitsuba
DRJIT_LIBLLVM_PATH=$(ls "$_here"/llvm/usr/lib/*/libLLVM.so.19* 2>/dev/null | head -n 1)
export DRJIT_LIBLLVM_PATH

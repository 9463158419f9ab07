#!/usr/bin/env bash
# veinbench: one entry point for setup, the demo and the tests.
#   ./run.sh          set up (system packages, .venv, the project) and run the demo render
#   ./run.sh test     set up if needed and run the whole test suite
#   ./run.sh ARGS...  set up if needed and run `veinbench ARGS...`
set -euo pipefail
cd "$(dirname "$0")"

# Dr.Jit's LLVM backend needs LLVM >= 16; Debian 12's default LLVM 15 aborts ("Cannot select: fminimum").
ensure_llvm() {
    # Debian 12's libllvm19 ships libLLVM.so.19.1, later ones libLLVM-19.so
    if ! ldconfig -p | grep -Eq 'libLLVM(-19\.so|\.so\.19)'; then
        local sudo=""
        [ "$(id -u)" -eq 0 ] || sudo="sudo"
        echo "[setup] installing libllvm19 from Debian's packages"
        $sudo apt-get update -qq
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq libllvm19
    fi
}

# Reinstall the project only when its dependency list changed.
ensure_venv() {
    local stamp=.venv/.veinbench-installed
    local want
    want=$(sha256sum pyproject.toml | cut -d' ' -f1)
    if [ ! -x .venv/bin/python ]; then
        echo "[setup] creating .venv"
        python3 -m venv .venv
    fi
    if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
        echo "[setup] installing veinbench and its dependencies into .venv"
        .venv/bin/python -m pip install -q --upgrade pip
        .venv/bin/python -m pip install -q -e ".[test]"
        echo "$want" > "$stamp"
    fi
}

ensure_llvm
ensure_venv

case "${1:-demo}" in
    demo) exec .venv/bin/veinbench demo ;;
    test) shift; exec .venv/bin/python -m pytest -n 2 "$@" ;;
    *)    exec .venv/bin/veinbench "$@" ;;
esac

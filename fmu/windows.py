"""binaries/win64/QuadrupedCpg.dll (x86_64-pc-windows-gnu): the build and its checks, for
`fmu/package.py --win64` (`make fmu-all`) and tests/windows/run.py.

1. The crate's staticlib for the target, by Debian's rustc-web and cargo-web with the target's
   std built from Debian's rust-web-src (`-Zbuild-std`; RUSTC_BOOTSTRAP because the flag is
   unstable: the source is the compiler's own, so this is the std that compiler would ship).
   No toolchain is downloaded. Everything goes to target/win64, so a second build is quick.
2. The DLL linked from it by mingw-w64 with a .def file written from the 34 FMI 2.0 names
   (a PE DLL exports what the .def lists; the ELF version script does not apply), libgcc
   static (no libgcc_s_seh-1.dll beside it), reproducibly (no timestamp, no symbol table).
3. The checks: it exports exactly those names and imports only DLLs of every Windows 10+.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TARGET = "x86_64-pc-windows-gnu"
TARGET_DIR = ROOT / "target" / "win64"
ARCHIVE = TARGET_DIR / TARGET / "release" / "libquadruped_cpg.a"
# Debian's, not rustup's (those on PATH may be rustup's proxies): rustc-web and cargo-web.
RUSTC = "/usr/bin/rustc"
CARGO = "/usr/bin/cargo"
MIN_RUSTC = (1, 89)  # edition 2024 and nalgebra 0.35
CC = "x86_64-w64-mingw32-gcc"
OBJDUMP = "x86_64-w64-mingw32-objdump"
# What rustc links a std staticlib for the target against (`--print native-static-libs`);
# the linker keeps only those whose functions are used.
NATIVE_LIBS = ["-lkernel32", "-lntdll", "-luserenv", "-lws2_32", "-ldbghelp"]
# Every Windows 10 and later has these: the kernel, the C runtime that ships with Windows
# (msvcrt.dll), and the API set of WaitOnAddress (Windows 8+), which std's locks use.
ALLOWED_IMPORTS = {"kernel32.dll", "msvcrt.dll", "ntdll.dll", "api-ms-win-core-synch-l1-2-0.dll"}
# The Debian package of each tool, for the message when one is missing.
PACKAGES = {
    RUSTC: "rustc-web",
    CARGO: "cargo-web",
    CC: "gcc-mingw-w64-x86-64",
    OBJDUMP: "binutils-mingw-w64-x86-64",
}


class CheckError(Exception):
    """The DLL is not what the FMU may ship."""


def fail(message: str) -> None:
    sys.exit(f"fmu/windows.py: {message}")


def run(*cmd: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, check=True, cwd=ROOT, text=True, **kw)


def have(tool: str) -> bool:
    """An absolute path exists, or the name is on PATH."""
    return shutil.which(tool) is not None


def require_tools() -> None:
    """Stops with the Debian package to install if a tool is missing or too old."""
    missing = [PACKAGES[t] for t in PACKAGES if not have(t)]
    if missing:
        fail(f"missing {', '.join(missing)}: apt-get install {' '.join(missing)} (make fmu-all installs them as root)")
    version = run(RUSTC, "--version", capture_output=True).stdout
    found = tuple(int(x) for x in re.match(r"rustc (\d+)\.(\d+)", version).groups())
    if found < MIN_RUSTC:
        fail(f"{RUSTC} is {version.strip()}, older than {MIN_RUSTC[0]}.{MIN_RUSTC[1]}: "
             "apt-get update && apt-get install rustc-web cargo-web rust-web-src (bookworm-security has 1.96)")
    sysroot = run(RUSTC, "--print", "sysroot", capture_output=True).stdout.strip()
    if not (Path(sysroot) / "lib" / "rustlib" / "src" / "rust" / "library" / "Cargo.lock").exists():
        fail(f"the std source for {version.strip()} is missing: apt-get install rust-web-src")


def build_archive() -> Path:
    env = dict(os.environ, RUSTC=RUSTC, RUSTC_BOOTSTRAP="1", CARGO_TARGET_DIR=str(TARGET_DIR))
    # bindgen (fmi-sys) parses the FMI headers for the target: clang needs the target's stddef.h.
    gcc_include = run(CC, "-print-file-name=include", capture_output=True).stdout.strip()
    env[f"BINDGEN_EXTRA_CLANG_ARGS_{TARGET.replace('-', '_')}"] = f"-I{gcc_include}"
    subprocess.run(
        [CARGO, "rustc", "--quiet", "--release", "--lib", "--crate-type", "staticlib", "--target", TARGET,
         "-Zbuild-std=std,panic_unwind"],
        check=True, cwd=ROOT, env=env,
    )
    return ARCHIVE


def link(archive: Path, dest: Path, exports: list[str]) -> None:
    """Links dest from the staticlib; the .def file lists exports, and the DLL exports nothing else."""
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        definition = Path(tmp) / f"{dest.stem}.def"
        definition.write_text("EXPORTS\n" + "".join(f"    {name}\n" for name in exports), encoding="ascii")
        run(
            CC, "-shared", "-o", str(dest), str(definition), str(archive),
            "-static-libgcc", "-Wl,--gc-sections", "-Wl,-O1",
            "-Wl,--dynamicbase", "-Wl,--nxcompat", "-Wl,--high-entropy-va",
            # The same sources give the same bytes, as for the .so: no timestamp, and no COFF symbol
            # table (for debuggers only; it differed between two cold builds, the loaded sections did not).
            "-Wl,--no-insert-timestamp", "-Wl,--strip-all",
            *NATIVE_LIBS,
        )


def build(dest: Path, exports: list[str]) -> None:
    require_tools()
    link(build_archive(), dest, exports)


def exports_of(dll: Path) -> list[str]:
    """The names of the export table (objdump -p's [Ordinal/Name Pointer] Table)."""
    text = run(OBJDUMP, "-p", str(dll), capture_output=True).stdout
    table = text.partition("[Ordinal/Name Pointer] Table")[2]
    return sorted(m.group(1) for m in re.finditer(r"^\s+\[\s*\d+\]\s+(\S+)$", table.split("\n\n")[0], re.M))


def imports_of(dll: Path) -> dict[str, list[str]]:
    """Each imported DLL (lower case) with its functions, from objdump -p's import tables."""
    text = run(OBJDUMP, "-p", str(dll), capture_output=True).stdout
    section = text.partition("The Import Tables")[2].partition("The Export Tables")[0]
    imports: dict[str, list[str]] = {}
    for block in section.split("DLL Name: ")[1:]:
        name, _, rest = block.partition("\n")
        functions = re.findall(r"^\s+[0-9a-f]+\s+\d+\s+(\S+)$", rest, re.M)
        imports.setdefault(name.strip().lower(), []).extend(functions)
    return imports


def check(dll: Path, exports: list[str]) -> dict[str, list[str]]:
    """Raises CheckError unless dll exports exactly `exports` and imports only ALLOWED_IMPORTS; returns the imports."""
    found = exports_of(dll)
    if found != sorted(exports):
        missing = sorted(set(exports) - set(found))
        stray = sorted(set(found) - set(exports))
        raise CheckError(f"{dll.name} exports the wrong symbols: missing {missing}, stray {stray}")
    imports = imports_of(dll)
    if not imports:
        raise CheckError(f"{dll.name}: no import table found in objdump -p's output")
    beyond = sorted(set(imports) - ALLOWED_IMPORTS)
    if beyond:
        raise CheckError(f"{dll.name} imports {beyond} beyond {sorted(ALLOWED_IMPORTS)}")
    return imports

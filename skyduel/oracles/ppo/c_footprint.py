"""Flash, RAM and a cycle estimate of the exported C policy on the Crazyflie's STM32F405 (Cortex-M4F).

``cortex_m4_footprint(directory)`` cross-compiles the exported files with ``arm-none-eabi-gcc -std=c99
-Wall -Wextra -Werror -O2 -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard``, reads the sections
with ``arm-none-eabi-size`` and the multiply-add loop with ``arm-none-eabi-objdump``; where newlib is
installed it also links the policy into a bare program (``--specs=nosys.specs``, ``-lm``, unused sections
dropped) to count what the linker adds (``expm1f``) against an empty program. The cycle estimate is
static: the instructions of the innermost loop, costed with the Cortex-M4 instruction timings (ARM DDI
0439B: single-register VLDM 2 cycles, VMUL/VADD 1, ALU 1, a taken branch 1 + pipeline refill, counted 3),
times the network's multiply-adds. It ignores flash wait states (the weights are read from flash through the
ART accelerator), the per-neuron overhead and the ELU's ``expm1f``, so it is a lower bound; measure on the
vehicle (docs/how-to/onboard.md says how).
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any

from skyduel.errors import ConfigError

__all__ = ["CORTEX_M4_FLAGS", "STM32F405_FLASH", "STM32F405_RAM", "cortex_m4_footprint", "format_footprint"]

CORTEX_M4_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-mcpu=cortex-m4", "-mthumb",
                   "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard")
STM32F405_FLASH = 1024 * 1024
"""STM32F405RG flash [bytes] (the Crazyflie 2.1 Brushless' MCU)."""
STM32F405_RAM = 192 * 1024
"""STM32F405RG RAM [bytes]: 128 KB SRAM + 64 KB core-coupled memory."""
CLOCK_HZ = 168e6
_CYCLES = {"vldmia": 2, "vldr": 2, "vmul.f32": 1, "vadd.f32": 1, "vfma.f32": 1, "vmla.f32": 3, "ldr": 2,
           "ldr.w": 2}
_BRANCH_TAKEN = 3


def _run(command: list[str]) -> str:
    """Run a tool; ``ConfigError`` with its message if it fails."""
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise ConfigError(f"{' '.join(command)} failed:\n{result.stderr.strip()}")
    return result.stdout


def _innermost_loop(disassembly: str) -> list[str]:
    """Mnemonics of the shortest backward-branch loop that multiplies floats (the dense inner loop)."""
    rows = []
    for line in disassembly.splitlines():
        match = re.match(r"\s*([0-9a-f]+):\s+(?:[0-9a-f]{4}\s?){1,2}\s+(\S+)\s*(.*)", line)
        if match:
            rows.append((int(match.group(1), 16), match.group(2), match.group(3)))
    best: list[str] = []
    for index, (_, mnemonic, operands) in enumerate(rows):
        target = re.match(r"([0-9a-f]+) <", operands)
        if not mnemonic.startswith("b") or target is None:
            continue
        start = int(target.group(1), 16)
        body = [m for address, m, _ in rows[:index + 1] if start <= address]
        if start < rows[index][0] and "vmul.f32" in body and (not best or len(body) < len(best)):
            best = body
    return best


_MAIN = """\
#include "skyduel_policy.h"
volatile float skyduel_sink;
int main(void)
{
    float obs[SKYDUEL_OBS_DIM] = {0.0f};
    float action[SKYDUEL_ACTION_DIM], rates[3], thrust;
    skyduel_policy_act(obs, action);
    skyduel_action_to_command(action, rates, &thrust);
    skyduel_sink = thrust + rates[0];
    return 0;
}
"""
_EMPTY_MAIN = "volatile float skyduel_sink;\nint main(void)\n{\n    skyduel_sink = 1.0f;\n    return 0;\n}\n"


def _linked_flash(compiler: str, size: str, source: Path, build: Path) -> int | None:
    """Flash [bytes] the policy adds to a bare linked program (libm included); None without newlib."""
    flags = [*CORTEX_M4_FLAGS, "--specs=nosys.specs", "-ffunction-sections", "-fdata-sections",
             "-Wl,--gc-sections"]
    totals = []
    programs = (("with_policy", _MAIN, [str(source / "skyduel_policy.c")]), ("empty", _EMPTY_MAIN, []))
    for name, text, extra in programs:
        (build / f"{name}.c").write_text(text)
        command = [compiler, *flags, "-I", str(source), str(build / f"{name}.c"), *extra, "-lm", "-o",
                   str(build / f"{name}.elf")]
        if subprocess.run(command, capture_output=True, text=True, check=False).returncode != 0:
            return None
        fields = _run([size, str(build / f"{name}.elf")]).splitlines()[1].split()
        totals.append(int(fields[0]) + int(fields[1]))
    return totals[0] - totals[1]


def cortex_m4_footprint(directory: str | Path) -> dict[str, Any] | None:
    """Section sizes, limits and a cycle estimate of the exported C policy; None without the toolchain."""
    compiler, size, objdump = (shutil.which(f"arm-none-eabi-{tool}") for tool in ("gcc", "size", "objdump"))
    if compiler is None or size is None or objdump is None:
        return None
    directory = Path(directory)
    source = directory / "src" if (directory / "src" / "skyduel_policy.c").is_file() else directory
    manifest = json.loads((source / "skyduel_policy.json").read_text())
    build = Path(tempfile.mkdtemp(prefix="skyduel-m4-"))
    objects = []
    for name in ("skyduel_policy", "skyduel_observation"):
        target = build / f"{name}.o"
        _run([compiler, *CORTEX_M4_FLAGS, "-I", str(source), "-c", str(source / f"{name}.c"), "-o",
              str(target)])
        objects.append(target)
    text = data = bss = 0
    for line in _run([size, *map(str, objects)]).splitlines()[1:]:
        fields = line.split()
        text, data, bss = text + int(fields[0]), data + int(fields[1]), bss + int(fields[2])
    loop = _innermost_loop(_run([objdump, "-d", str(objects[0])]))
    per_iteration = sum(_CYCLES.get(m, 1) for m in loop[:-1]) + _BRANCH_TAKEN
    cycles = per_iteration * int(manifest["multiply_adds"])
    return {"flash_bytes": text + data, "ram_bytes": data + bss, "flash_limit": STM32F405_FLASH,
            "linked_flash_bytes": _linked_flash(compiler, size, source, build),
            "ram_limit": STM32F405_RAM, "inner_loop": loop, "cycles_per_multiply_add": per_iteration,
            "multiply_adds": int(manifest["multiply_adds"]), "cycles_per_step": cycles,
            "milliseconds_per_step": cycles / CLOCK_HZ * 1e3, "flags": list(CORTEX_M4_FLAGS)}


def format_footprint(footprint: dict[str, Any]) -> str:
    """Three lines: flash and RAM against the STM32F405's, and the cycle estimate."""
    flash, ram = footprint["flash_bytes"], footprint["ram_bytes"]
    loop = " ".join(footprint["inner_loop"])
    linked = footprint.get("linked_flash_bytes")
    linked_text = f" ({linked} B linked, libm's expm1f included)" if linked else ""
    return (f"cortex-m4f: flash {flash} B{linked_text} of {footprint['flash_limit']} B "
            f"({100 * flash / footprint['flash_limit']:.1f} %), RAM {ram} B of {footprint['ram_limit']} B "
            f"({100 * ram / footprint['ram_limit']:.2f} %)\n"
            f"cortex-m4f: inner loop {loop} = {footprint['cycles_per_multiply_add']} cycles per multiply-add"
            f" x {footprint['multiply_adds']}\n"
            f"cortex-m4f: >= {footprint['cycles_per_step']} cycles per step = "
            f"{footprint['milliseconds_per_step']:.2f} ms at 168 MHz of the 20 ms policy period (a lower "
            "bound: no flash wait states, no expm1f)")

# SPDX-License-Identifier: Apache-2.0
"""One line naming the machine a benchmark ran on: timings mean little without it.

The project's figures were measured on two kinds of 2-core VM (an Intel Xeon and an AMD
EPYC) whose detector times differ by 2x; a table that names its CPU says which it was.
"""
import os
from pathlib import Path

# Instruction sets that decide onnxruntime's INT8 / float speed on x86.
SPEED_FLAGS = ('avx2', 'avx512f', 'avx512_vnni', 'avx_vnni', 'avx512_bf16', 'amx_int8')


def cpu_description(cpuinfo=Path('/proc/cpuinfo')):
    """'<model name>, <n> CPUs, <flags of SPEED_FLAGS present>, load average <1 min>'."""
    model, flags = 'unknown CPU', set()
    try:
        for line in Path(cpuinfo).read_text().splitlines():
            key, _, value = line.partition(':')
            if key.strip() == 'model name' and model == 'unknown CPU':
                model = value.strip()
            elif key.strip() == 'flags' and not flags:
                flags = set(value.split())
    except OSError:
        pass
    present = [f for f in SPEED_FLAGS if f in flags] or ['no AVX2']
    return (f'{model}, {os.cpu_count()} CPUs, {" ".join(present)}, '
            f'load average {os.getloadavg()[0]:.2f}')

# SPDX-License-Identifier: Apache-2.0
from safedrive_common.machine import cpu_description


def test_names_the_model_and_the_speed_flags(tmp_path):
    cpuinfo = tmp_path / 'cpuinfo'
    cpuinfo.write_text('processor\t: 0\nmodel name\t: AMD EPYC\n'
                       'flags\t\t: fpu avx2 avx512f avx512_vnni sse2\n\n'
                       'processor\t: 1\nmodel name\t: other\nflags\t\t: fpu\n')
    line = cpu_description(cpuinfo)
    assert line.startswith('AMD EPYC, ')
    assert 'avx2 avx512f avx512_vnni,' in line and 'load average' in line


def test_an_unreadable_cpuinfo_still_gives_a_line(tmp_path):
    line = cpu_description(tmp_path / 'missing')
    assert line.startswith('unknown CPU, ') and 'no AVX2' in line

# SPDX-License-Identifier: Apache-2.0
"""Missing, truncated or malformed inputs: one clear error naming the file, no bag left."""
import shutil
import subprocess

import pytest
from safedrive_bag_tools.kitti2bag import ConversionOptions, convert_drive
from safedrive_common.kitti import KittiFormatError
from safedrive_common.testing import venv_script
import yaml

PNG = 'image_02/data/0000000004.png'
OXTS = 'oxts/data/0000000006.txt'
SCAN = 'velodyne_points/data/0000000002.bin'
STAMPS = 'image_02/timestamps.txt'


def truncate(path):
    data = path.read_bytes()
    path.write_bytes(data[:len(data) // 2])


def garbage(path):
    path.write_bytes(b'this is not an image\n' * 10)


def short_line(path):
    path.write_text(' '.join(path.read_text().split()[:29]) + '\n')


def word_in_line(path):
    fields = path.read_text().split()
    fields[8] = 'fast'
    path.write_text(' '.join(fields) + '\n')


def odd_size(path):
    path.write_bytes(path.read_bytes()[:-6])


def few_lines(path):
    path.write_text('\n'.join(path.read_text().splitlines()[:5]) + '\n')


def bad_stamp(path):
    lines = path.read_text().splitlines()
    lines[3] = '2011-09-26 13:02'
    path.write_text('\n'.join(lines) + '\n')


CASES = [
    # (file, damage, options, words the message must contain)
    (PNG, truncate, {}, 'not a readable PNG'),
    (PNG, garbage, {}, 'not a readable PNG'),
    (OXTS, short_line, {}, '29 values; an oxts line has 30'),
    (OXTS, word_in_line, {}, 'fast'),
    (SCAN, odd_size, {'lidar': True}, 'multiple of 16 bytes'),
    (STAMPS, few_lines, {}, 'frame 5 needs line 6'),
    (STAMPS, bad_stamp, {}, 'is not "YYYY-MM-DD hh:mm:ss.fffffffff"'),
]


@pytest.mark.parametrize('relative, damage, options, words', CASES,
                         ids=[f'{c[0].split("/")[0]}-{c[1].__name__}' for c in CASES])
def test_damaged_file_is_named_and_no_bag_is_left(drive_copy, tmp_path, relative, damage,
                                                  options, words):
    drive = drive_copy(copy=(relative,))
    damage(drive / relative)
    bag = tmp_path / 'out' / 'bag'
    with pytest.raises(KittiFormatError) as error:
        convert_drive(drive, bag, ConversionOptions(progress=False, **options))
    message = str(error.value)
    assert str(drive / relative) in message and words in message, message
    assert not (tmp_path / 'out').exists() or not any((tmp_path / 'out').iterdir()), \
        'a bag or a staging folder was left behind'


def test_missing_calibration_and_images_are_named(drive_copy, tmp_path):
    drive = drive_copy()
    (drive.parent / 'calib_cam_to_cam.txt').unlink()
    with pytest.raises(KittiFormatError, match='calib_cam_to_cam.txt: calibration file not'):
        convert_drive(drive, tmp_path / 'bag', ConversionOptions(progress=False))
    with pytest.raises(KittiFormatError, match='image_02/data: folder not found'):
        convert_drive(tmp_path, tmp_path / 'bag2', ConversionOptions(progress=False))
    assert not (tmp_path / 'bag').exists() and not (tmp_path / 'bag2').exists()


def test_failed_overwrite_keeps_the_old_bag(drive_copy, bag_0002, tmp_path):
    """--overwrite replaces a bag only once the new one is complete."""
    old = tmp_path / 'bag'
    shutil.copytree(bag_0002, old)
    before = {p.name: p.read_bytes() for p in old.iterdir()}
    drive = drive_copy(copy=(OXTS,))
    short_line(drive / OXTS)
    with pytest.raises(KittiFormatError):
        convert_drive(drive, old, ConversionOptions(progress=False, overwrite=True))
    assert {p.name: p.read_bytes() for p in old.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith('.')) == []


def test_cli_prints_one_line_and_exits_2(drive_copy, tmp_path):
    drive = drive_copy(copy=(PNG,))
    garbage(drive / PNG)
    result = subprocess.run([venv_script('safedrive-kitti2bag'), str(drive), '-o',
                             str(tmp_path / 'bag'), '--no-progress'],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert f'[kitti2bag] error: {drive / PNG}: not a readable PNG' in result.stderr
    assert 'Traceback' not in result.stderr
    assert not (tmp_path / 'bag').exists()


@pytest.mark.parametrize('frame', [0, 5])
def test_a_missing_image_is_an_error_naming_it(drive_copy, tmp_path, frame):
    """A drive without one PNG at the start or in the middle: no bag with a silent gap."""
    relative = f'image_02/data/{frame:010d}.png'
    drive = drive_copy(skip=(relative,))
    with pytest.raises(KittiFormatError) as error:
        convert_drive(drive, tmp_path / 'bag', ConversionOptions(progress=False))
    message = str(error.value)
    assert f'{drive / relative}: image not found' in message, message
    assert '--skip-missing-images' in message, message
    assert not (tmp_path / 'bag').exists()


def test_skip_missing_images_is_logged_and_in_the_metadata(drive_copy, tmp_path, caplog):
    drive = drive_copy(skip=('image_02/data/0000000005.png',))
    bag = tmp_path / 'bag'
    with caplog.at_level('WARNING', logger='safedrive.kitti2bag'):
        report = convert_drive(drive, bag, ConversionOptions(progress=False,
                                                             skip_missing_images=True))
    assert '0000000005.png: image not found; 1 frame(s) skipped' in caplog.text
    assert report.counts['/camera/image_raw'] == report.frames == 9
    metadata = yaml.safe_load((bag / 'metadata.yaml').read_text())
    custom = metadata['rosbag2_bagfile_information']['custom_data']
    assert custom['safedrive.missing_images'].startswith('skipped frames 5 '), custom

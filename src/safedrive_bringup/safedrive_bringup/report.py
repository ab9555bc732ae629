# SPDX-License-Identifier: Apache-2.0
"""The demo's outputs from a recorded run: summary, danger timeline, bird's-eye views, video."""
from collections import Counter
from pathlib import Path

import numpy as np

from safedrive_bringup.recording import iter_images, STAGE_CHAIN

LEVEL_NAMES = {0: 'none', 1: 'level 1', 2: 'level 2', 3: 'level 3', 4: 'EBA'}
ZONE_EDGES_M = (2.0, 5.0, 10.0)   # danger / attention / safe zone limits (paper)


def percentile_ms(values_ns, q):
    return float(np.percentile(np.asarray(values_ns) / 1e6, q)) if len(values_ns) else float('nan')


def latencies_ns(recording, start_kind, end_kind):
    """Per frame: when `end_kind` appeared minus when `start_kind` appeared (recorder clock)."""
    start, end = recording.received[start_kind], recording.received[end_kind]
    return [end[s] - start[s] for s in sorted(start) if s in end]


def latency_table(recording):
    """{stage: (frames, p50 ms, p95 ms, max ms)} for each stage and image -> danger."""
    pairs = list(zip(STAGE_CHAIN[:-1], STAGE_CHAIN[1:])) + [('image', 'danger')]
    table = {}
    for start, end in pairs:
        values = latencies_ns(recording, start, end)
        name = 'end to end (image -> danger)' if (start, end) == ('image', 'danger') \
            else f'{start} -> {end}'
        table[name] = (len(values), percentile_ms(values, 50), percentile_ms(values, 95),
                       max(values) / 1e6 if values else float('nan'))
    return table


def ego_speed_source(recording, bag_notes=None):
    """Where the graph's ego speed came from in this run, in words.

    The camera when the egomotion node published (camera-only graph), else the bag's
    /vehicle/twist as replayed (with kitti2bag's note of how it was made), else none.
    """
    if recording.counts.get('egomotion'):
        return 'camera (safedrive_egomotion)'
    if recording.counts.get('twist'):
        note = (bag_notes or {}).get('safedrive.ego_speed_source')
        return "the bag's /vehicle/twist" + (f' ({note})' if note else '')
    return 'none (no egomotion and no /vehicle/twist in the recording)'


def summarize(recording, source_stamps, device_levels=None, ego_source=None):
    """Figures of one run as a dict (see format_summary).

    Frames in = camera frames of the played bag; a frame counts as answered when a /danger
    message with its stamp was recorded.
    """
    images = source_stamps
    danger = recording.messages['danger']
    answered = [s for s in images if s in danger]
    levels = Counter(int(danger[s].haptic_level) for s in answered)
    return {
        'frames_in': len(images),
        'frames_with_danger': len(answered),
        'dropped_frames': len(images) - len(answered),
        'invalid_danger': sum(1 for s in answered if not danger[s].valid),
        'danger_levels': {LEVEL_NAMES[k]: levels.get(k, 0) for k in LEVEL_NAMES},
        'device_levels': device_levels,
        'eba_requests': eba_episodes(recording.eba),
        'max_danger': max((float(danger[s].max_danger) for s in answered), default=0.0),
        'latency': latency_table(recording),
        'ego_speed_source': ego_source,
    }


def eba_episodes(eba_messages):
    """Times the EBA request went active: /eba/request is a state republished at a fixed
    rate, so counting active messages would count time, not requests."""
    episodes, active = 0, False
    for _, msg in eba_messages:
        if msg.active and not active:
            episodes += 1
        active = bool(msg.active)
    return episodes


def format_summary(summary):
    lines = [
        f"frames in (camera images):        {summary['frames_in']}",
        f"frames with a /danger message:    {summary['frames_with_danger']}",
        f"dropped frames (no /danger):      {summary['dropped_frames']}",
        f"/danger marked invalid:           {summary['invalid_danger']}",
        f"highest D:                        {summary['max_danger']:.2f}",
        'haptic level asked by /danger:    ' + ', '.join(
            f'{k} {v}' for k, v in summary['danger_levels'].items()),
    ]
    if summary['device_levels'] is not None:
        lines.append('level changes the device got:     ' + (', '.join(
            f'{k} {v}' for k, v in summary['device_levels'].items()) or 'none'))
    lines.append(f"EBA request episodes:             {summary['eba_requests']}")
    if summary.get('ego_speed_source'):
        lines.append(f"ego speed source:                 {summary['ego_speed_source']}")
    lines.append('latency on the recorder clock      frames   p50 ms   p95 ms   max ms')
    for name, (count, p50, p95, worst) in summary['latency'].items():
        lines.append(f'  {name:<31} {count:>6} {p50:>8.1f} {p95:>8.1f} {worst:>8.1f}')
    return '\n'.join(lines)


def plot_timeline(recording, source_stamps, path):
    """D of the most dangerous object and the haptic level over the camera frames."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    camera = set(source_stamps)
    frames = [(s, m) for s, m in recording.danger_frames() if s in camera]
    t = (np.array([s for s, _ in frames], dtype=np.int64) - min(source_stamps)) / 1e9
    fig, (ax_d, ax_l) = plt.subplots(2, 1, sharex=True, figsize=(9, 5))
    ax_d.plot(t, [m.max_danger for _, m in frames], '.-', label='max D')
    for threshold in (7, 8, 9, 10):
        ax_d.axhline(threshold, color='grey', lw=0.5, ls='--')
    invalid = [ti for ti, (_, m) in zip(t, frames) if not m.valid]
    if invalid:
        ax_d.plot(invalid, [0] * len(invalid), 'rx', label='invalid')
    ax_d.set(ylabel='D of most dangerous object', ylim=(0, 10.5))
    ax_d.legend(loc='upper left')
    ax_l.step(t, [m.haptic_level if m.valid else np.nan for _, m in frames], where='post')
    ax_l.set(xlabel='time since first frame [s]', ylabel='haptic level',
             yticks=list(LEVEL_NAMES), yticklabels=list(LEVEL_NAMES.values()), ylim=(-0.2, 4.2))
    fig.suptitle(f'Danger timeline: {recording.path.name}')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def select_frames(recording, count=4):
    """The frame with the highest D plus evenly spaced ones, in time order."""
    frames = recording.danger_frames()
    if not frames:
        return []
    chosen = {frames[int(i)][0] for i in np.linspace(0, len(frames) - 1, count - 1)}
    chosen.add(max(frames, key=lambda f: f[1].max_danger)[0])
    return sorted(chosen)


def plot_birds_eye(recording, stamp, path, title=''):
    """Objects of one frame on the road, coloured by D, with the paper's zone lines."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    danger = recording.messages['danger'].get(stamp)
    by_track = {o.track_id: o for o in danger.objects} if danger is not None else {}
    tracks = recording.messages['tracks'].get(stamp)
    fig, ax = plt.subplots(figsize=(5, 7))
    for edge in ZONE_EDGES_M:
        for side in (-1, 1):
            ax.axvline(side * edge, color='grey', lw=0.8, ls='--' if edge < 10 else '-')
    ax.axvspan(-2, 2, color='red', alpha=0.06)
    xs, ys, ds = [], [], []
    for track in (tracks.tracks if tracks is not None else []):
        d = by_track[track.id].danger if track.id in by_track else 0.0
        xs.append(track.lateral_m)
        ys.append(track.longitudinal_m)
        ds.append(d)
        ax.annotate(f'{track.id} {track.class_name}\nD {d:.1f}',
                    (track.lateral_m, track.longitudinal_m), fontsize=7,
                    xytext=(4, 4), textcoords='offset points')
    points = ax.scatter(xs, ys, c=ds, cmap='RdYlGn_r', vmin=0, vmax=10, s=60,
                        edgecolors='black')
    fig.colorbar(points, ax=ax, label='danger D')
    ax.plot([0], [0], 'k^', ms=10)
    ax.set(xlim=(10, -10), ylim=(0, 50), xlabel='lateral y [m] (left +)',
           ylabel='longitudinal x [m] from the front bumper', title=title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _label(bgr, text, bottom_left, colour, scale):
    """Text on a dark box, readable on sky and asphalt alike."""
    import cv2

    (width, height), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
    x, y = bottom_left
    cv2.rectangle(bgr, (x, y - height - base - 2), (x + width + 4, y), (0, 0, 0), -1)
    cv2.putText(bgr, text, (x + 2, y - base), cv2.FONT_HERSHEY_SIMPLEX, scale, colour, 1,
                cv2.LINE_AA)


def _annotate(bgr, recording, stamp, index):
    """Tracked boxes with '#id range D' (safedrive_viz's label and colour) and a status."""
    import cv2
    from safedrive_viz.overlay import danger_bgr255, track_label

    danger = recording.messages['danger'].get(stamp)
    valid = danger is not None and danger.valid
    by_track = {o.track_id: o.danger for o in danger.objects} if valid else {}
    tracks = recording.messages['tracks'].get(stamp)
    for track in (tracks.tracks if tracks is not None else []):
        box = track.last_measurement.detection
        if track.missed_frames or not box.size_x > 0:
            continue   # box is from an older frame
        d = by_track.get(track.id)
        colour = danger_bgr255(d)
        x1, y1 = int(box.center_x - box.size_x / 2), int(box.center_y - box.size_y / 2)
        x2, y2 = int(box.center_x + box.size_x / 2), int(box.center_y + box.size_y / 2)
        cv2.rectangle(bgr, (x1, y1), (x2, y2), colour, 2)
        label = f'{track.class_name} ' + track_label(track.id, track.longitudinal_m, d) \
            + f' {track.lateral_m:+.1f}m'
        _label(bgr, label, (x1, max(40, y1)), colour, 0.45)
    status = 'no /danger for this frame' if danger is None else (
        f'max D {danger.max_danger:.1f}  haptic {LEVEL_NAMES.get(danger.haptic_level)}'
        + ('' if danger.valid else f'  INVALID: {danger.invalid_reason}'))
    _label(bgr, f'frame {index}  {status}', (0, 26), (255, 255, 255), 0.6)


def write_video(bag_path, recording, path, fps=10.0):
    """The camera images, annotated, as H.264 (yuv420p, faststart) mp4 that browsers play.

    Encoded with PyAV's libx264; yuv420p needs even sizes, so an odd last row or column
    (KITTI's 375 rows) is padded with black. Returns the number of frames written.
    """
    import av

    container = stream = None
    frames = 0
    try:
        for stamp, rgb in iter_images(bag_path):
            bgr = np.ascontiguousarray(rgb[..., ::-1])
            if container is None:
                height, width = bgr.shape[0] + bgr.shape[0] % 2, bgr.shape[1] + bgr.shape[1] % 2
                container = av.open(str(path), 'w', options={'movflags': '+faststart'})
                stream = container.add_stream('libx264', rate=int(round(fps)))
                stream.width, stream.height, stream.pix_fmt = width, height, 'yuv420p'
                stream.options = {'crf': '23', 'preset': 'veryfast'}
            _annotate(bgr, recording, stamp, frames)
            padded = np.zeros((stream.height, stream.width, 3), np.uint8)
            padded[:bgr.shape[0], :bgr.shape[1]] = bgr
            frame = av.VideoFrame.from_ndarray(padded, format='bgr24')
            container.mux(stream.encode(frame))
            frames += 1
        if container is not None:
            container.mux(stream.encode(None))   # flush the encoder
    finally:
        if container is not None:
            container.close()
    return frames


def write_report(recording_path, out_dir, source_bag, device_levels=None, video=True):
    """All demo outputs for the recorded run; returns (summary, {name: path})."""
    from safedrive_bringup.recording import (bag_custom_data, read_recording,
                                             source_image_stamps)

    out_dir = Path(out_dir)
    recording = read_recording(recording_path)
    source_stamps = source_image_stamps(source_bag)
    summary = summarize(recording, source_stamps, device_levels,
                        ego_speed_source(recording, bag_custom_data(source_bag)))
    files = {'summary': out_dir / 'summary.txt', 'timeline': out_dir / 'danger_timeline.png'}
    files['summary'].write_text(format_summary(summary) + '\n')
    plot_timeline(recording, source_stamps, files['timeline'])
    stamps = recording.image_stamps
    for stamp in select_frames(recording):
        index = stamps.index(stamp) if stamp in stamps else 0
        files[f'bev_{index:03d}'] = out_dir / f'birds_eye_frame_{index:03d}.png'
        plot_birds_eye(recording, stamp, files[f'bev_{index:03d}'], f'frame {index}')
    if video:
        files['video'] = out_dir / 'annotated.mp4'
        write_video(recording_path, recording, files['video'])
    return summary, files

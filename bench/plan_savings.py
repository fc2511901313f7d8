#!/usr/bin/env python3
"""Time the planner saves against everything on, at the error each reaches.

For each scene: a pt reference (--spp REF_SPP), then rc with the planner (default) and rc with
--option planner=0 (everything on), each REPEATS times in alternation; prints per scene the plan's
skipped effects, the median times (integrator + planner), their ratio, and each image's relMSE
against the reference and relative bias of the image sum. Ratios only within one run.

    bench/plan_savings.py BUILD_DIR SIZE SCENE.json...
"""
import json, os, subprocess, sys, tempfile
import numpy as np
import OpenEXR, Imath

REF_SPP, REPEATS = 512, 3


def load(path):
    f = OpenEXR.InputFile(path)
    dw = f.header()['dataWindow']
    w, h = dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1
    pt = Imath.PixelType(Imath.PixelType.FLOAT)
    return np.stack([np.frombuffer(f.channel(c, pt), dtype=np.float32).reshape(h, w) for c in 'RGB'], -1)


def render(vrc, scene, out, args):
    stats = out + '.json'
    subprocess.run([vrc, scene, '-o', out, '-q', '--stats', stats] + args, check=True)
    s = json.load(open(stats))
    return load(out), s['time_s'] + s.get('plan', {}).get('time_s', 0.0), s


def main():
    build, size, scenes = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
    vrc = os.path.join(build, 'vrc-render')
    tmp = tempfile.mkdtemp()
    print('| scene | skipped | rc planned s | rc all-on s | time ratio | relMSE planned | relMSE all-on | bias planned | bias all-on |')
    print('|---|---|---|---|---|---|---|---|---|')
    for path in scenes:
        d = json.load(open(path))
        d['camera']['width'] = d['camera']['height'] = size
        base = os.path.dirname(os.path.abspath(path))
        for k in ('shapes',):  # relative OBJ paths resolve against the scene's folder
            for sh in d.get(k, []):
                if 'file' in sh and not os.path.isabs(sh['file']):
                    sh['file'] = os.path.join(base, sh['file'])
        scene = os.path.join(tmp, os.path.basename(path))
        json.dump(d, open(scene, 'w'))
        ref, _, _ = render(vrc, scene, os.path.join(tmp, 'ref.exr'), ['--integrator', 'pt', '--spp', str(REF_SPP)])
        times = {'on': [], 'off': []}
        imgs = {}
        for r in range(REPEATS):
            for mode in ('on', 'off'):
                img, t, s = render(vrc, scene, os.path.join(tmp, mode + '.exr'),
                                   ['--integrator', 'rc', '--option', 'planner=' + ('1' if mode == 'on' else '0')])
                times[mode].append(t)
                imgs[mode] = img
                if mode == 'on':
                    skipped = [e['name'] for e in s['plan']['effects'] if not e['enabled'] and e['name'] != 'sh']
        rel = lambda a: float(np.mean((a - ref) ** 2 / (ref ** 2 + 1e-2)))
        bias = lambda a: float(a.sum() / ref.sum() - 1.0)
        ton, toff = float(np.median(times['on'])), float(np.median(times['off']))
        print('| %s | %s | %.3f | %.3f | %.2fx | %.5f | %.5f | %+.4f | %+.4f |' % (
            os.path.basename(path)[:-5], ', '.join(skipped) or '-', ton, toff, toff / ton,
            rel(imgs['on']), rel(imgs['off']), bias(imgs['on']), bias(imgs['off'])))
        sys.stdout.flush()


if __name__ == '__main__':
    main()

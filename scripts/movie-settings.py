#!/usr/bin/python3
"""Measures x264's preset and CRF on gpf's own 1080p movies: size, quality and encoding speed.

For each movie scene it makes a lossless reference once (`gpf run SCENE --set movie.crf=0`,
x264 lossless in the YUV 4:2:0 that every movie uses), then encodes that reference with the
ffmpeg command-line tool (the same libx264 that gpf links, 2 threads as gpf's encoder) at every
preset and CRF asked for, and measures each result against the reference: bitrate and size,
SSIM and PSNR (ffmpeg's ssim and psnr filters, all planes), and the encoder's CPU time per
frame (the child's user + system time, minus that of decoding the reference alone). Prints a
markdown table per scene, as in docs/performance.md#movie-size.

    /usr/bin/python3 scripts/movie-settings.py [--gpf build/gpf] [--work /tmp/movie-settings]
        [--scenes plug-movie,shear-layers,near-wall-rough] [--presets ultrafast,veryfast,...]
        [--crf 23,26,28] [--pairs ultrafast:23,superfast:28,...]

Needs the ffmpeg command-line tool (Debian: ffmpeg, which scripts/install-deps.sh installs).
The references are kept in --work and reused when present.
"""
import argparse
import json
import os
import re
import resource
import subprocess
import sys
import time

FPS = 30  # the scenes' movie.fps


def child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def timed(cmd):
    """Runs cmd; returns (wall seconds, CPU seconds of the child, stderr)."""
    c0, t0 = child_cpu(), time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(" ".join(cmd) + ":\n" + r.stderr[-2000:])
    return time.monotonic() - t0, child_cpu() - c0, r.stderr


def frames_of(path):
    out = subprocess.run(["ffprobe", "-v", "error", "-count_packets", "-select_streams", "v:0",
                          "-show_entries", "stream=nb_read_packets,width,height",
                          "-of", "json", path], capture_output=True, text=True, check=True)
    s = json.loads(out.stdout)["streams"][0]
    return int(s["nb_read_packets"]), int(s["width"]), int(s["height"])


def reference(gpf, scene, work):
    out = os.path.join(work, scene)
    movie = os.path.join(out, "movie.mp4")
    if not os.path.exists(movie):
        subprocess.run([gpf, "run", f"scenes/{scene}.toml", "--out", out, "--quiet",
                        "--set", "movie.crf=0", "--set", "movie.preset=ultrafast"], check=True)
    return movie


def quality(encoded, ref):
    _, _, err = timed(["ffmpeg", "-hide_banner", "-nostats", "-threads", "2", "-i", encoded,
                       "-threads", "2", "-i", ref, "-filter_threads", "2",
                       "-lavfi", "[0:v][1:v]ssim;[0:v][1:v]psnr", "-f", "null", "-"])
    ssim = float(re.search(r"SSIM .* All:([0-9.]+)", err).group(1))
    psnr = re.search(r"PSNR .* average:([0-9.inf]+)", err).group(1)
    return ssim, float(psnr)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--gpf", default="build/gpf")
    ap.add_argument("--work", default="/tmp/movie-settings")
    ap.add_argument("--scenes", default="plug-movie,shear-layers,near-wall-rough")
    ap.add_argument("--presets", default="ultrafast,superfast,veryfast,faster,medium")
    ap.add_argument("--crf", default="23,26,28,30")
    ap.add_argument("--pairs", default="",
                    help="PRESET:CRF,... instead of every preset with every CRF")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    results = []
    for scene in args.scenes.split(","):
        ref = reference(args.gpf, scene, args.work)
        frames, w, h = frames_of(ref)
        seconds = frames / FPS
        # Decoding the reference alone: what every encode below also spends.
        _, decode_cpu, _ = timed(["ffmpeg", "-hide_banner", "-nostats", "-threads", "1", "-i",
                                  ref, "-f", "null", "-"])
        print(f"\n### {scene}: {frames} frames of {w}x{h} ({seconds:.1f} s at {FPS} fps), "
              f"lossless reference {os.path.getsize(ref) / 1e6:.1f} MB\n")
        print("| preset | crf | MB | Mb/s | SSIM | PSNR dB | encoder CPU ms/frame | "
              "encoder fps on 2 cores |")
        print("|---|---|---|---|---|---|---|---|")
        pairs = [(p.split(":")[0], int(p.split(":")[1])) for p in args.pairs.split(",") if p] \
            or [(p, int(c)) for p in args.presets.split(",") for c in args.crf.split(",")]
        for preset, crf in pairs:
            out = os.path.join(args.work, f"{scene}-{preset}-{crf}.mp4")
            wall, cpu, _ = timed(["ffmpeg", "-hide_banner", "-nostats", "-y", "-threads",
                                  "1", "-i", ref, "-c:v", "libx264", "-preset", preset,
                                  "-crf", str(crf), "-threads", str(args.threads),
                                  "-pix_fmt", "yuv420p", "-an", out])
            encode_cpu = max(cpu - decode_cpu, 1e-9)
            size = os.path.getsize(out)
            ssim, psnr = quality(out, ref)
            ms = 1000 * encode_cpu / frames
            # Two encoder threads on two free cores at best: 2 / (CPU s per frame).
            fps2 = 2 * frames / encode_cpu
            r = dict(scene=scene, preset=preset, crf=crf, mb=size / 1e6,
                     mbps=8 * size / seconds / 1e6, ssim=ssim, psnr=psnr, ms=ms, fps2=fps2,
                     wall=wall)
            results.append(r)
            print(f"| {preset} | {crf} | {r['mb']:.1f} | {r['mbps']:.1f} | {ssim:.4f} | "
                  f"{psnr:.1f} | {ms:.1f} | {fps2:.0f} |", flush=True)
            os.remove(out)
    with open(os.path.join(args.work, "results.json"), "w") as f:
        json.dump(results, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())

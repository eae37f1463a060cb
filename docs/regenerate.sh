#!/usr/bin/env bash
# Regenerates every figure and image the documentation shows, from the
# current code, with the commands the pages print under them. Each
# command's printed table goes to docs/runs/<name>.txt beside it, so that
# a page's numbers can be checked against the run that made its pictures.
#
# Usage, from the repository root: bash docs/regenerate.sh [name ...]
# where a name is one of: figure tune tune-1000ns lit lit-3000ns spheres
# meshes convergence visibility z-tails
# (all of them when none is given). Timings depend on the machine and on
# what else runs on it: run it on a quiet one.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked -p ris-cli
ris=target/release/ris
mkdir -p docs/runs docs/render

run() {
    local name=$1
    shift
    echo "== $name: ris $*" >&2
    # A failed command fails the script; the table is written whole.
    "$ris" "$@" >"docs/runs/$name.txt.tmp"
    mv "docs/runs/$name.txt.tmp" "docs/runs/$name.txt"
}

wanted() {
    [ ${#names[@]} -eq 0 ] && return 0
    local n
    for n in "${names[@]}"; do [ "$n" = "$1" ] && return 0; done
    return 1
}

names=("$@")
# docs/correctness.md: the law of Y against g and p.
wanted figure && run figure figure --out docs/figure.svg
# docs/tradeoff.md: the tuner on the book's problem, cheap and costly.
wanted tune && run tune tune --plot docs/tune-book.svg
wanted tune-1000ns && run tune-1000ns tune --integrand-cost-ns 1000 --plot docs/tune-book-1000ns.svg
# docs/lighting.md: 1000 point lights, 8 frames of moving lights, every
# method at equal time per frame, with the error images. Reuse draws 8
# fresh candidates (--reuse-m): it gathers the rest across pixels and
# frames, and 32 cost more time for the same error.
wanted lit && run lit render --method all --frames 8 --motion --reuse-m 8 --shadow-ray-ns 300 \
    --out docs/render/lit.png --reference target/lit-reference.png
# docs/lighting.md: the same with shadow rays ten times dearer (16 spp,
# the images left in target/).
wanted lit-3000ns && run lit-3000ns render --method all --frames 8 --motion --reuse-m 8 \
    --shadow-ray-ns 3000 --spp 16 --out target/lit-3000ns.png --reference target/lit-reference.png
# docs/lighting.md: 16 spherical lights, light and BSDF candidates.
wanted spheres && run spheres render --lights 16 --light-radius 0.25 --method all \
    --frames 8 --motion --reuse-m 8 --shadow-ray-ns 300 --out docs/render/spheres.png \
    --reference target/spheres-reference.png
# docs/lighting.md: the scene of emissive meshes, 10 080 emitting triangles
# in eight moving bulbs over a torus (docs/scenes.md), every method at
# equal time per frame.
wanted meshes && run meshes render --mesh-lights 10000 --method all --frames 8 --motion \
    --reuse-m 8 --shadow-ray-ns 300 --out docs/render/meshes.png \
    --reference target/meshes-reference.png
# docs/lighting.md: MSE against seconds for every method.
wanted convergence && run convergence render --convergence --frames 8 --motion --reuse-m 8 \
    --shadow-ray-ns 300 --out docs/render/lit.png --reference target/lit-reference.png
# docs/lighting.md: visibility reuse at equal chains (not equal time),
# 8 seeds per setting: each render's MSE and shadow rays.
if wanted visibility; then
    echo "== visibility: ris render --visibility off|biased|unbiased, seeds 1-8" >&2
    for scene in "--lights 1000" "--lights 16 --light-radius 0.25"; do
        for method in reuse spatiotemporal; do
            for visibility in off biased unbiased; do
                for seed in 1 2 3 4 5 6 7 8; do
                    # shellcheck disable=SC2086
                    echo "$scene $method $visibility $seed $("$ris" render $scene --method "$method" \
                        --frames 8 --motion --reuse-m 8 --size 128x128 --spp 4 \
                        --visibility "$visibility" --seed "$seed" --json --out target/visibility.png)"
                done
            done
        done
    done >docs/runs/visibility.txt.tmp
    mv docs/runs/visibility.txt.tmp docs/runs/visibility.txt
fi
# docs/lighting.md: the 1/Z weighting's heavy tails (issue 25's case), the
# MSE of 16x16 renders at 32, 128 and 512 spp for seeds 1-8, and the
# per-pixel variance of cli/tests/z_tails.rs.
if wanted z-tails; then
    echo "== z-tails: ris render --reuse-weights z|pairwise, seeds 1-8; cli/tests/z_tails.rs" >&2
    {
        for weights in z pairwise; do
            for seed in 1 2 3 4 5 6 7 8; do
                line="$weights seed $seed:"
                for spp in 32 128 512; do
                    line="$line $spp spp $("$ris" render --method spatiotemporal --lights 16 \
                        --light-radius 0.25 --frames 4 --motion --size 16x16 --spp "$spp" \
                        --reuse-weights "$weights" --seed "$seed" --json --out target/z.png |
                        grep -o '"mse":[^,}]*')"
                done
                echo "$line"
            done
        done
        cargo test --release --locked -p ris-cli --test z_tails -- --nocapture 2>&1 |
            grep -E '^(z|pairwise|1/Z)|^  (pixel|MSE)|^test '
    } >docs/runs/z-tails.txt.tmp
    mv docs/runs/z-tails.txt.tmp docs/runs/z-tails.txt
fi
echo "done: docs/runs/ holds the tables" >&2

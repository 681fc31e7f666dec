#!/usr/bin/env bash
# Real photos and fonts for the domain-randomised renders (render_sequences
# --photos DIR). Fetches the chosen Debian packages with apt-get (idempotent:
# a package already downloaded is not fetched again), unpacks them without
# installing (they are data only, and libreoffice-common would pull an office
# suite), then converts a licence-checked subset into DIR (default data/photos,
# ignored by git) with a sorted list file photos.txt. The licences and authors
# of every file are in docs/photo_attribution.md (written by the converter).
# Run as root on CI, or as a user who may run apt-get download.
set -euo pipefail
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
OUT=${CPT_PHOTOS:-$REPO/data/photos}
CACHE=${CPT_PHOTO_CACHE:-$REPO/data/photo_debs}
PKGS=(
  lomiri-wallpapers-16.04 lomiri-wallpapers-20.04  # CC0 / CC-BY / CC-BY-SA scene photos
  mate-backgrounds                                 # GPL-2+ nature close-ups, wood
  libreoffice-common                               # MPL-2.0 photo textures (palette/standard.sob)
  tuxpaint-stamps-default                          # GPL-2 object cut-outs
  fonts-dejavu-core fonts-dejavu-extra fonts-liberation2 fonts-freefont-ttf
)
mkdir -p "$CACHE" "$OUT"
cd "$CACHE"
missing=()
for p in "${PKGS[@]}"; do
  ls "${p}"_*.deb >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "[photo_assets] downloading ${missing[*]}"
  apt-get download "${missing[@]}" 2>/dev/null || {
    SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
    $SUDO apt-get update -qq
    apt-get download "${missing[@]}"
  }
fi
for p in "${PKGS[@]}"; do
  deb=$(ls "${p}"_*.deb | sort | tail -1)
  [ -f "x/$p/.unpacked" ] && [ "x/$p/.unpacked" -nt "$deb" ] && continue
  rm -rf "x/$p" && mkdir -p "x/$p"
  dpkg-deb -x "$deb" "x/$p" && touch "x/$p/.unpacked"
done
# Debian's python3 with python3-opencv (scripts/install_deps.sh), not a pyenv one.
/usr/bin/python3 "$REPO/scripts/photo_assets.py" "$CACHE/x" "$OUT" "$REPO/docs/photo_attribution.md"

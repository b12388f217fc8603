"""Draw the shipped target images: ``scenarios/images/letter.png``, ``blobs.png``, ``poster.png``.

The study is ``studies/target_images.py``; ``--help`` lists its options.
"""

from studies.target_images import main

if __name__ == "__main__":
    raise SystemExit(main())

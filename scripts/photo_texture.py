"""A photograph as a printed texture: exact moments by grid lines against edges.

The study is ``studies/photo_texture.py``; ``--help`` lists its options.
"""

from studies.photo_texture import main

if __name__ == "__main__":
    raise SystemExit(main())

"""python -m verify.testing.properties KEY [--spec-out PATH]: re-run one finding."""

import argparse

from .findings import FINDINGS, reproduce_finding


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m verify.testing.properties",
                                 description="Re-run one of verify.testing.properties.FINDINGS.")
    ap.add_argument("key", choices=[f.key for f in FINDINGS])
    ap.add_argument("--spec-out", default=None, metavar="PATH",
                    help="also write the finding's spec (for tvswarm simulate)")
    a = ap.parse_args(argv)
    reproduce_finding(a.key, spec_out=a.spec_out)


if __name__ == "__main__":
    main()

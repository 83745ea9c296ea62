"""``footsim serve``: the studio, a local web page to design a foot with the mouse (footsim.studio).

    footsim serve [--port 8050] [--params FILE] [--host ADDRESS] [--scheduler tcp://HOST:PORT]

Open http://127.0.0.1:8050 in a browser: each tab has its own design, re-simulated as you edit it
(docs/studio.md). The server binds to 127.0.0.1 unless --host says otherwise; the page has no
login, so another interface lets anyone who reaches it use the server. Ctrl-C stops it.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from footsim.cli.common import Parser, flags

LOCAL = ("127.0.0.1", "localhost")


def parser() -> argparse.ArgumentParser:
    ap = Parser(prog="footsim serve", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--port", type=int, default=8050, help="TCP port (default 8050)")
    ap.add_argument("--host", default="127.0.0.1", metavar="ADDRESS",
                    help="interface to bind (default 127.0.0.1; the page has no login)")
    ap.add_argument("--params", type=Path, metavar="FILE",
                    help="the preset every new tab starts from (TOML, SI units); default: the embedded paper.toml")
    ap.add_argument("--scheduler", metavar="ADDRESS",
                    help="a Dask scheduler (tcp://HOST:PORT) for the studies' surveys; default: local threads")
    return ap


def main(argv: list[str] | None = None) -> int:
    """``footsim serve ARGV``: serves until interrupted (exit 130); bad input raises InputError naming the flags."""
    with flags():
        args = parser().parse_args(argv)
        if args.host not in LOCAL:
            print(f"warning: serving on {args.host}: the studio has no login; anyone who reaches port "
                  f"{args.port} there can use it", file=sys.stderr)
        from footsim.studio import server
        server.serve(args.port, args.host, args.params, args.scheduler,
                     ready=lambda url: print(f"footsim studio at {url} (Ctrl-C stops it)", flush=True))
    return 0

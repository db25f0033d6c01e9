"""The wheel carries the top-level networks/ folder (the source of the bundled networks and
the benchmark references) as package data vesselnet/networks/."""
import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent


class BuildWithNetworks(build_py):
    def run(self):
        super().run()
        dst = Path(self.build_lib) / "vesselnet" / "networks"
        for src in [*ROOT.glob("networks/*.json"), *ROOT.glob("networks/reference/*.csv")]:
            target = dst / src.relative_to(ROOT / "networks")
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, target)


setup(cmdclass={"build_py": BuildWithNetworks})

"""The one place that initialises Taichi.

Every part of vesselnet (library, CLI, tests, examples) calls :func:`init` before it
builds a solver.  Taichi allows one runtime per process (a second ``ti.init`` wipes all
fields), so the first call wins and later calls only check that they ask for the same
thing.  Double precision (``default_fp=ti.f64``) and ``fast_math=False`` are fixed:
well-balancing to round-off and reproducible Newton iterations depend on them.
"""
from __future__ import annotations

import contextlib
import os
import sys

import taichi as ti

_STATE = {"arch": None}


def _short_source_positions() -> None:
    """Taichi 1.7 turns every Python AST node of a kernel into a source-position message
    for its debug info, laying out the line and a ^^^ marker with textwrap: that is most
    of the Python-side cost of preparing the big fused kernels on every start (about a
    second per process, measured in docs/performance.md, "Start-up"), even when the
    compiled code comes from the offline cache.  The message keeps its file, line,
    function and source line, without the marker."""
    try:
        from taichi.lang.ast.ast_transformer_utils import ASTTransformerContext as Ctx
    except ImportError:                  # another Taichi: leave it as it is
        return
    if not hasattr(Ctx, "get_pos_info") or getattr(Ctx, "_vesselnet_short", False):
        return

    def get_pos_info(self, node):
        line = self.src[node.lineno - 1] if 0 < node.lineno <= len(self.src) else ""
        return (f'File "{self.file}", line {node.lineno + self.lineno_offset}, in '
                f"{self.func.func.__name__}:\n{line}\n")
    Ctx.get_pos_info = get_pos_info
    Ctx._vesselnet_short = True


_short_source_positions()


_BLOCKS = {}                 # file -> {first line of a def (its first decorator): last line}


def _source_lines(func, file, getsourcelines):
    """inspect.getsourcelines(func) for a function defined in a file: the lines from its
    first decorator to its last statement and the number of the first.  Each file is
    parsed once for the extent of all its functions instead of tokenised again for each
    (inspect's way, a tenth of a second per start for the kernels' functions)."""
    import ast
    import linecache
    lines = linecache.getlines(file) if file else []
    if file not in _BLOCKS:
        blocks = {}
        try:
            todo = list(ast.parse("".join(lines)).body)
        except (SyntaxError, ValueError):
            todo = []
        while todo:                      # statements only: a def is never inside an expression
            node = todo.pop()
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                first = min([d.lineno for d in node.decorator_list] + [node.lineno])
                blocks[first] = node.end_lineno
            for _, value in ast.iter_fields(node):
                if isinstance(value, list):
                    todo.extend(v for v in value if isinstance(v, (ast.stmt, ast.excepthandler)))
        _BLOCKS[file] = blocks
    code = getattr(func, "__code__", None)
    end = _BLOCKS[file].get(code.co_firstlineno) if code is not None else None
    if end is None:
        return getsourcelines(func)
    return lines[code.co_firstlineno - 1:end], code.co_firstlineno


_WHITESPACE = str.maketrans("\t\n\x0b\x0c\r", "     ")


def _filled(line: str) -> str:
    """textwrap.fill(line, tabsize=4, width=9999), Taichi's normalisation of a source line,
    for a line shorter than the width: tabs expanded, other whitespace made spaces, the
    trailing whitespace dropped (an all-blank line becomes empty)."""
    return line.expandtabs(4).translate(_WHITESPACE).rstrip(" ")


def _cached_function_sources() -> None:
    """Taichi 1.7 reads and re-wraps the source of a Taichi function at every call site it
    inlines (inspect.getsourcelines and textwrap.fill of every line, 1,000 times for the
    fused kernels), on every start, offline cache or not.  The source of a function does
    not change within a process: read it once per function; parse, globals and the rest
    as Taichi does."""
    try:
        import ast
        import textwrap
        from inspect import getsourcefile, getsourcelines

        from taichi.lang import kernel_impl as K
        from taichi.lang.ast.ast_transformer_utils import ASTTransformerContext
    except ImportError:
        return
    original = getattr(K, "_get_tree_and_ctx", None)
    if original is None or getattr(original, "_vesselnet_cached", False):
        return
    sources = {}

    def get_tree_and_ctx(self, excluded_parameters=(), is_kernel=True, arg_features=None,
                         args=None, ast_builder=None, is_real_function=False):
        hit = sources.get(self.func)
        if hit is None:
            file = getsourcefile(self.func)
            src, start_lineno = _source_lines(self.func, file, getsourcelines)
            src = [_filled(line) for line in src]
            hit = sources[self.func] = (file, src, start_lineno, textwrap.dedent("\n".join(src)))
        file, src, start_lineno, text = hit
        tree = ast.parse(text)
        tree.body[0].decorator_list = []
        global_vars = K._get_global_vars(self.func)
        if is_kernel or is_real_function:
            for i in self.template_slot_locations:
                global_vars[self.arguments[i].name] = args[i]
        return tree, ASTTransformerContext(
            excluded_parameters=excluded_parameters, is_kernel=is_kernel, func=self,
            arg_features=arg_features, global_vars=global_vars, argument_data=args, src=src,
            start_lineno=start_lineno, file=file, ast_builder=ast_builder,
            is_real_function=is_real_function)
    get_tree_and_ctx._vesselnet_cached = True
    K._get_tree_and_ctx = get_tree_and_ctx


_cached_function_sources()


def _quick_class_check() -> None:
    """Every @ti.func and @ti.kernel asks whether it is defined in a class body by reading
    the decorating line through inspect.getframeinfo, which looks up the module of the frame
    among all loaded modules: a third of importing vesselnet's kernels.  The line itself,
    from linecache, is the same answer."""
    try:
        import linecache

        from taichi.lang import kernel_impl as K
    except ImportError:
        return
    patterns = getattr(K, "_KERNEL_CLASS_STACKFRAME_STMT_RES", None)
    if patterns is None or getattr(K._inside_class, "_vesselnet_quick", False):
        return

    def inside_class(level_of_class_stackframe):
        try:
            frame = sys._getframe(level_of_class_stackframe)
            line = linecache.getline(frame.f_code.co_filename, frame.f_lineno).strip()
        except (ValueError, AttributeError):
            return False
        return any(p.match(line) for p in patterns)
    inside_class._vesselnet_quick = True
    K._inside_class = inside_class


_quick_class_check()


def init(arch: str | None = None, *, threads: int | None = None, quiet: bool = True) -> str:
    """Initialise Taichi once per process and return the architecture in use.

    Parameters
    ----------
    arch : "cpu" (default) or "cuda"; ``None`` reads ``VESSELNET_ARCH`` (default cpu).
        "cuda" falls back to the CPU with a warning when no CUDA device is present.
    threads : CPU threads; ``None`` reads ``VESSELNET_THREADS`` (default: the CPUs this
        process may use, see :func:`usable_cpus`).  The fused kernels run one worker per
        thread (see kernels/workers.py), so on a machine whose cores are busy with other work,
        fewer threads (or 1) run better.
    """
    if arch is None:
        arch = os.environ.get("VESSELNET_ARCH", "cpu")
    arch = arch.lower()
    if arch not in ("cpu", "cuda"):
        raise ValueError(f"arch must be 'cpu' or 'cuda', got {arch!r}")
    if threads is None and os.environ.get("VESSELNET_THREADS"):
        threads = os.environ["VESSELNET_THREADS"]
    if threads is not None:
        given = threads
        try:
            threads = int(threads)
        except ValueError:
            threads = 0
        if threads < 1:
            raise ValueError(f"threads (VESSELNET_THREADS) must be a positive integer, "
                             f"got {given!r}")
    if _STATE["arch"] is not None:
        return _STATE["arch"]
    # advanced_optimization=False: Taichi's own IR optimisations (LLVM still optimises the
    # code) cost most of the compile time of the big fused kernels and gained nothing
    # measurable at run time (docs/performance.md, "Compile time")
    kwargs = dict(default_fp=ti.f64, default_ip=ti.i32, fast_math=False,
                  advanced_optimization=False, log_level=ti.WARN if quiet else ti.INFO)
    kwargs["cpu_max_num_threads"] = int(threads) if threads else usable_cpus()
    if arch == "cuda":
        with contextlib.redirect_stdout(sys.stderr):     # Taichi's "Starting on arch" line
            ti.init(arch=ti.cuda, **kwargs)
        used = "cuda" if ti.lang.impl.current_cfg().arch == ti.cuda else "cpu"
        if used != "cuda":
            import warnings
            warnings.warn("CUDA requested but not available; running on the CPU")
    else:
        with contextlib.redirect_stdout(sys.stderr):
            ti.init(arch=ti.cpu, **kwargs)
        used = "cpu"
    _STATE["arch"] = used
    return used


@contextlib.contextmanager
def vector_codegen(enabled: bool = True):
    """Kernels first called inside compile with Taichi's LLVM vectors: a ti.Vector value is
    one LLVM vector (``real_matrix_scalarize=False``) instead of one scalar per element that
    LLVM must put together again.  The lane kernels need it to run as SIMD code; scalar kernels
    are faster without it (their small vectors; docs/performance.md), and Taichi 1.7's
    vector path has gaps the lane code avoids (kernels/lanemath.py).  The
    switch matters only when a kernel compiles (its first call for a set of template
    arguments): the setting each kernel was compiled with stays with it."""
    cfg = ti.lang.impl.current_cfg()
    old = cfg.real_matrix_scalarize
    cfg.real_matrix_scalarize = not enabled
    try:
        yield
    finally:
        cfg.real_matrix_scalarize = old


def usable_cpus(cpu_max: str = "/sys/fs/cgroup/cpu.max") -> int:
    """CPUs this process may run on: its affinity mask, capped by a cgroup CPU quota
    (containers).  Taichi's own default counts every core of the host, which would put
    spinning workers on cores the process cannot have."""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        n = os.cpu_count() or 1
    try:
        with open(cpu_max) as fh:
            quota, period = fh.read().split()[:2]
        if quota != "max":
            n = min(n, max(1, int(-(-int(quota) // int(period)))))
    except (OSError, ValueError):
        pass
    return max(1, n)


def cpu_threads() -> int:
    """Taichi's CPU threads (``cpu_max_num_threads``); call after :func:`init`."""
    return int(ti.lang.impl.current_cfg().cpu_max_num_threads)


def current_arch() -> str | None:
    """The architecture Taichi was initialised with, or None before :func:`init`."""
    return _STATE["arch"]

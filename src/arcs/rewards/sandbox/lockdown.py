"""The OS boundary: how the sandbox worker locks itself down before it reads any reward source.

Runs inside the worker process only (:mod:`.worker`), after numpy and the
curated namespace are imported (imports open files) and before the first
message is read.  In order:

1. a check that the process has one thread (a seccomp filter binds the threads
   that exist when it is loaded; the worker never starts another);
2. ``PR_SET_PDEATHSIG``: the kernel kills the worker when its trainer dies;
3. an empty environment and no file descriptor but stdin/stdout/stderr and
   its pipe (the worker was started in a new session by the trainer);
4. where the kernel allows it, new user and network namespaces (no network at all);
5. rlimits: address space, CPU seconds, file size (its captured output),
   open files (none beyond those it has), processes, no core files;
6. where the kernel has it, a Landlock domain that handles every file-system
   right with no rule (no file can be opened, created or executed), no TCP
   bind/connect, and signals scoped to the worker itself;
7. the seccomp filter (:data:`ALLOWED`): what computing on numpy arrays over a
   pipe needs.  Everything else fails with ``EPERM``; ``execve``, ``ptrace``
   and cross-process memory access kill the process.  ``mmap``/``mprotect``
   may not map executable memory.

Steps 1, 2, 3, 5 and 7 are required: :func:`lock_down` raises
:class:`LockdownError` when one cannot be applied; 4 and 6 are extra layers,
named in the returned list when they were applied.
"""

from __future__ import annotations

import ctypes
import errno
import os
import resource
import signal
from typing import Any

ALLOWED = (
    "read", "write", "readv", "writev", "close", "lseek", "fstat", "brk", "mmap", "munmap", "mremap",
    "mprotect", "madvise", "futex", "clock_gettime", "clock_getres", "gettimeofday", "clock_nanosleep",
    "nanosleep", "sched_yield", "getpid", "gettid", "getuid", "geteuid", "getgid", "getegid", "getppid",
    "rt_sigaction", "rt_sigprocmask", "rt_sigreturn", "sigaltstack", "getrandom", "getrusage", "exit",
    "exit_group", "restart_syscall", "set_robust_list", "rseq", "sched_getaffinity", "uname",
)
FATAL = ("execve", "execveat", "ptrace", "process_vm_readv", "process_vm_writev", "kexec_load", "bpf")
_PROT_EXEC = 0x4
_AT_EMPTY_PATH = 0x1000
_PR_SET_PDEATHSIG = 1
_PR_SET_NO_NEW_PRIVS = 38
_CLONE_NEWUSER = 0x10000000
_CLONE_NEWNET = 0x40000000
_SYS_LANDLOCK_CREATE_RULESET = 444
_SYS_LANDLOCK_RESTRICT_SELF = 446


class LockdownError(RuntimeError):
    """A required layer of the boundary could not be applied."""


def _libc() -> ctypes.CDLL:
    return ctypes.CDLL(None, use_errno=True)


def _threads() -> int:
    return len(os.listdir("/proc/self/task"))


def _close_fds(keep: set[int]) -> None:
    for name in os.listdir("/proc/self/fd"):
        fd = int(name)
        if fd not in keep:
            try:
                os.close(fd)
            except OSError:
                pass  # the listing's own descriptor, already gone


def _vm_bytes() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0


def _set_limit(which: int, value: int) -> None:
    _, hard = resource.getrlimit(which)
    if hard != resource.RLIM_INFINITY:
        value = min(value, hard)
    resource.setrlimit(which, (value, value))


def _namespaces(libc: ctypes.CDLL) -> bool:
    return libc.unshare(_CLONE_NEWUSER | _CLONE_NEWNET) == 0


def _landlock(libc: ctypes.CDLL) -> bool:
    """No file-system access, no TCP, signals scoped to the worker (as far as the kernel's ABI goes)."""
    libc.syscall.restype = ctypes.c_long
    abi = libc.syscall(_SYS_LANDLOCK_CREATE_RULESET, None, ctypes.c_size_t(0), ctypes.c_uint32(1))
    if abi < 1:
        return False
    fs = (1 << 13) - 1  # execute, write, read file, read dir, remove, make char/dir/reg/sock/fifo/block/sym
    if abi >= 2:
        fs |= 1 << 13  # refer
    if abi >= 3:
        fs |= 1 << 14  # truncate
    if abi >= 5:
        fs |= 1 << 15  # ioctl on devices
    fields = [fs, 0b11 if abi >= 4 else 0, 0b11 if abi >= 6 else 0]  # net: bind/connect TCP; scope
    size = 8 if abi < 4 else (16 if abi < 6 else 24)
    attr = (ctypes.c_uint64 * 3)(*fields)
    fd = libc.syscall(_SYS_LANDLOCK_CREATE_RULESET, ctypes.byref(attr), ctypes.c_size_t(size), ctypes.c_uint32(0))
    if fd < 0:
        return False
    try:
        return libc.syscall(_SYS_LANDLOCK_RESTRICT_SELF, ctypes.c_int(fd), ctypes.c_uint32(0)) == 0
    finally:
        os.close(fd)


def _binding() -> Any:
    try:
        import pyseccomp
    except (ImportError, OSError) as exc:  # no binding, or no libseccomp.so.2
        raise LockdownError(f"no seccomp binding: {exc} (pip install pyseccomp; apt-get install libseccomp2)") \
            from None
    return pyseccomp


def _seccomp(sc: Any) -> None:
    f = sc.SyscallFilter(sc.ERRNO(errno.EPERM))
    f.set_attr(sc.Attr.CTL_TSYNC, 1)
    for name in ALLOWED:
        if name in ("mmap", "mprotect"):
            f.add_rule(sc.ALLOW, name, sc.Arg(2, sc.MASKED_EQ, _PROT_EXEC, 0))
        else:
            f.add_rule(sc.ALLOW, name)
    f.add_rule(sc.ALLOW, "newfstatat", sc.Arg(3, sc.MASKED_EQ, _AT_EMPTY_PATH, _AT_EMPTY_PATH))  # fstat(fd)
    for name in FATAL:
        f.add_rule(sc.KILL_PROCESS, name)
    f.load()


def lock_down(keep_fds: tuple[int, ...], memory_mb: int, cpu_s: int, output_bytes: int,
              parent_pid: int) -> list[str]:
    """Apply the boundary to this process; the layers applied, in order."""
    sc = _binding()  # imported first: every later layer narrows what the process can open
    if _threads() != 1:
        raise LockdownError(f"the worker has {_threads()} threads before its lockdown (expected 1)")
    libc = _libc()
    layers: list[str] = []
    if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0 or os.getppid() != parent_pid:
        raise LockdownError("cannot tie the worker's life to its trainer (PR_SET_PDEATHSIG)")
    os.environ.clear()
    _close_fds({0, 1, 2, *keep_fds})
    layers.append("empty environment, no inherited descriptors, own session")
    if _namespaces(libc):
        layers.append("user and network namespaces")
    as_bytes = _vm_bytes() + memory_mb * 1024 * 1024
    try:
        _set_limit(resource.RLIMIT_AS, as_bytes)
        _set_limit(resource.RLIMIT_CPU, max(1, cpu_s))
        _set_limit(resource.RLIMIT_FSIZE, output_bytes)
        _set_limit(resource.RLIMIT_NOFILE, max(keep_fds) + 1)
        _set_limit(resource.RLIMIT_NPROC, 0)
        _set_limit(resource.RLIMIT_CORE, 0)
    except (ValueError, OSError) as exc:
        raise LockdownError(f"cannot set the worker's rlimits: {exc}") from None
    layers.append(f"rlimits (address space +{memory_mb} MB, CPU {cpu_s} s, output {output_bytes} bytes, "
                  f"no new files or processes)")
    if libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
        raise LockdownError("cannot set no_new_privs")
    if _landlock(libc):
        layers.append("landlock (no file-system access, no TCP, signals scoped)")
    _seccomp(sc)
    layers.append("seccomp filter (no open, exec, socket, thread or process creation, kill, ptrace)")
    return layers


def sandbox_probe() -> str | None:
    """Why this machine cannot lock a worker down (None when it can); cheap, for error messages."""
    try:
        import pyseccomp  # noqa: F401
    except (ImportError, OSError) as exc:
        return f"no seccomp binding: {exc} (pip install pyseccomp; apt-get install libseccomp2)"
    if not os.path.isdir("/proc/self/task"):
        return "no /proc (not Linux?)"
    return None

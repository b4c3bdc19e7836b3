# What the first write to fresh anonymous memory costs on this machine, in 4 KiB pages and
# advised for huge pages (as src/vk/buffer.rs advises a CPU device's buffers): 100 MiB
# written a byte a page, three times in a row (each mapping unmapped after), after a pause
# of PAUSE seconds in which the kernel may hand free memory back to a virtual machine's host.
# Usage: python3 first-touch.py PAUSE
import mmap, sys, time

SIZE = 100 << 20
pause = float(sys.argv[1])
for huge in (True, False):
    time.sleep(pause)
    for attempt in range(3):
        m = mmap.mmap(-1, SIZE, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
        if huge:
            m.madvise(mmap.MADV_HUGEPAGE)
        start = time.perf_counter()
        for offset in range(0, SIZE, 4096):
            m[offset] = 1
        took = time.perf_counter() - start
        print(f"{'huge pages' if huge else '4 KiB pages'}, write {attempt + 1} after a "
              f"{pause:g} s pause: {took * 1e3:.1f} ms, {took * 1e3 / 100:.2f} ms a MiB")
        m.close()

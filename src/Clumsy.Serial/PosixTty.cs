using System.Runtime.InteropServices;
using Microsoft.Win32.SafeHandles;

namespace Clumsy.Serial;

/// <summary>
/// A tty opened non-blocking, read and written with plain system calls: a write goes out on the
/// caller's thread (bounded by <see cref="WriteTimeout"/> with <c>poll</c>), a read blocks in
/// <c>poll</c> slices of 100 ms so that <see cref="Stream.Dispose()"/> ends it.
/// </summary>
/// <remarks>One reader and one writer at a time (the callers serialise); any thread may dispose.</remarks>
internal sealed unsafe partial class PosixTty : Stream
{
    private const string Libc = "libc";
    private const int ORdWr = 2;
    private const int ONoCtty = 0x100;
    private const int ONonBlock = 0x800;
    private const short PollIn = 0x1;
    private const short PollOut = 0x4;
    private const short PollErr = 0x8;
    private const short PollHup = 0x10;
    private const short PollNval = 0x20;
    private const int EIntr = 4;
    private const int EIo = 5;
    private const int EAgain = 11;
    private const int ReadSliceMs = 100;

    private readonly SafeFileHandle _handle;
    private readonly string _path;
    private volatile bool _disposed;
    private int _writeTimeoutMs;

    private PosixTty(SafeFileHandle handle, string path, int writeTimeoutMs)
    {
        _handle = handle;
        _path = path;
        _writeTimeoutMs = writeTimeoutMs;
    }

    /// <summary>Linux (the open flags and error numbers here are Linux's, the same on x86-64 and AArch64).</summary>
    public static bool IsSupported => OperatingSystem.IsLinux();

    public override bool CanRead => true;

    public override bool CanWrite => true;

    public override bool CanSeek => false;

    public override bool CanTimeout => true;

    public override int WriteTimeout
    {
        get => _writeTimeoutMs;
        set => _writeTimeoutMs = value;
    }

    public override long Length => throw new NotSupportedException();

    public override long Position { get => throw new NotSupportedException(); set => throw new NotSupportedException(); }

    public static PosixTty Open(string path, int writeTimeoutMs)
    {
        int fd;
        fixed (byte* p = System.Text.Encoding.UTF8.GetBytes(path + "\0"))
        {
            fd = OpenNative(p, ORdWr | ONoCtty | ONonBlock);
        }

        if (fd < 0)
        {
            throw new IOException($"Could not open '{path}': {Marshal.GetPInvokeErrorMessage(Marshal.GetLastPInvokeError())}");
        }

        return new PosixTty(new SafeFileHandle(fd, ownsHandle: true), path, writeTimeoutMs);
    }

    public override void Write(byte[] buffer, int offset, int count)
    {
        ValidateBufferArguments(buffer, offset, count);
        Write(buffer.AsSpan(offset, count));
    }

    public override void Write(ReadOnlySpan<byte> buffer)
    {
        ObjectDisposedException.ThrowIf(_disposed, this);
        long deadline = System.Diagnostics.Stopwatch.GetTimestamp() + (_writeTimeoutMs * System.Diagnostics.Stopwatch.Frequency / 1000);
        bool added = false;
        try
        {
            _handle.DangerousAddRef(ref added);
            int fd = (int)_handle.DangerousGetHandle();
            fixed (byte* start = buffer)
            {
                int done = 0;
                while (done < buffer.Length)
                {
                    nint n = WriteNative(fd, start + done, (nuint)(buffer.Length - done));
                    if (n > 0)
                    {
                        done += (int)n;
                        continue;
                    }

                    int errno = Marshal.GetLastPInvokeError();
                    if (n < 0 && errno == EIntr)
                    {
                        continue;
                    }

                    if (n < 0 && errno != EAgain)
                    {
                        throw new IOException($"Writing to '{_path}' failed: {Marshal.GetPInvokeErrorMessage(errno)}");
                    }

                    long left = (deadline - System.Diagnostics.Stopwatch.GetTimestamp()) * 1000 / System.Diagnostics.Stopwatch.Frequency;
                    if (left <= 0 || Poll(fd, PollOut, (int)left) == 0)
                    {
                        throw new TimeoutException($"Writing to '{_path}' did not finish within {_writeTimeoutMs} ms ({done} of {buffer.Length} bytes written).");
                    }
                }
            }
        }
        finally
        {
            if (added)
            {
                _handle.DangerousRelease();
            }
        }
    }

    public override int Read(byte[] buffer, int offset, int count)
    {
        ValidateBufferArguments(buffer, offset, count);
        return Read(buffer.AsSpan(offset, count));
    }

    public override int Read(Span<byte> buffer)
    {
        if (buffer.IsEmpty)
        {
            return 0;
        }

        while (!_disposed)
        {
            bool added = false;
            try
            {
                _handle.DangerousAddRef(ref added);
                int fd = (int)_handle.DangerousGetHandle();
                short events = Poll(fd, PollIn, ReadSliceMs);
                if (events == 0)
                {
                    continue;
                }

                fixed (byte* p = buffer)
                {
                    nint n = ReadNative(fd, p, (nuint)buffer.Length);
                    if (n > 0)
                    {
                        return (int)n;
                    }

                    int errno = Marshal.GetLastPInvokeError();
                    if (n == 0 || errno == EIo || (events & (PollHup | PollErr | PollNval)) != 0)
                    {
                        return 0; // the other side hung up
                    }

                    if (errno is not (EAgain or EIntr))
                    {
                        throw new IOException($"Reading from '{_path}' failed: {Marshal.GetPInvokeErrorMessage(errno)}");
                    }
                }
            }
            catch (ObjectDisposedException)
            {
                return 0;
            }
            finally
            {
                if (added)
                {
                    _handle.DangerousRelease();
                }
            }
        }

        return 0;
    }

    public override void Flush()
    {
    }

    public override long Seek(long offset, SeekOrigin origin) => throw new NotSupportedException();

    public override void SetLength(long value) => throw new NotSupportedException();

    protected override void Dispose(bool disposing)
    {
        _disposed = true;
        if (disposing)
        {
            _handle.Dispose(); // closed once the calls in progress are out (reference counted)
        }

        base.Dispose(disposing);
    }

    /// <summary>Waits for <paramref name="events"/>; returns the events seen, 0 on timeout.</summary>
    private static short Poll(int fd, short events, int timeoutMs)
    {
        var pfd = new PollFd { Fd = fd, Events = events };
        while (true)
        {
            int r = PollNative(&pfd, 1, timeoutMs);
            if (r > 0)
            {
                return pfd.Revents;
            }

            if (r == 0 || Marshal.GetLastPInvokeError() != EIntr)
            {
                return 0;
            }
        }
    }

    [StructLayout(LayoutKind.Sequential)]
    private struct PollFd
    {
        public int Fd;
        public short Events;
        public short Revents;
    }

    // open(2) is variadic in C; without O_CREAT its mode is not read, and on x86-64 and AArch64 Linux a
    // variadic call with integer arguments passes them as a fixed one does.
    [LibraryImport(Libc, EntryPoint = "open", SetLastError = true)]
    private static partial int OpenNative(byte* path, int flags);

    [LibraryImport(Libc, EntryPoint = "read", SetLastError = true)]
    private static partial nint ReadNative(int fd, byte* buffer, nuint count);

    [LibraryImport(Libc, EntryPoint = "write", SetLastError = true)]
    private static partial nint WriteNative(int fd, byte* buffer, nuint count);

    [LibraryImport(Libc, EntryPoint = "poll", SetLastError = true)]
    private static partial int PollNative(PollFd* fds, nuint count, int timeoutMs);
}

using System.Diagnostics;

namespace ClumsyCore;

/// <summary>
/// The precise real-time clock: CLOCK_MONOTONIC timestamps and absolute-deadline sleeps through
/// futex waits on Linux (nanosecond resolution, interruptible by a <see cref="ClockSignal"/>),
/// optionally finishing each wait with a short spin.
/// </summary>
/// <remarks>
/// Off Linux it falls back to <see cref="Stopwatch"/> and millisecond event waits followed by a
/// spin, which is correct but coarser. Tests run that fallback on Linux too, through
/// <see cref="RealTimeClock(TimeSpan, bool)"/>.
/// </remarks>
internal sealed unsafe class RealTimeClock : DriveClock
{
    /// <summary>Below this much remaining time the fallback path spins instead of sleeping.</summary>
    private const long FallbackSpinNs = 2 * NanosecondsPerMillisecond;

    /// <summary>A futex word that is never woken, for waits without a signal (one per thread).</summary>
    [ThreadStatic]
    private static int[]? t_idleWord;

    /// <summary>How long before a deadline to stop sleeping and spin, in nanoseconds.</summary>
    private readonly long _spinNs;

    /// <summary>How long before a deadline to stop sleeping and spin.</summary>
    private readonly TimeSpan _spin;

    /// <summary>Whether this clock uses the Linux calls (<see cref="LinuxNative.IsSupported"/>) or the portable fallback.</summary>
    private readonly bool _native;

    public RealTimeClock(TimeSpan spin)
        : this(spin, LinuxNative.IsSupported)
    {
    }

    /// <summary>
    /// A clock that uses the Linux calls only where <paramref name="native"/> is true: false runs the portable
    /// fallback (<see cref="Stopwatch"/>, event waits) even on Linux, so that tests can run it there. True where
    /// <see cref="LinuxNative.IsSupported"/> is false would call what is not there.
    /// </summary>
    internal RealTimeClock(TimeSpan spin, bool native)
    {
        _spin = spin;
        _spinNs = ToNanoseconds(spin);
        _native = native;
    }

    /// <inheritdoc/>
    public override long Timestamp => _native
        ? LinuxNative.MonotonicNanoseconds()
        : (long)(Stopwatch.GetTimestamp() * (1_000_000_000.0 / Stopwatch.Frequency));

    /// <inheritdoc/>
    public override bool IsVirtual => false;

    /// <inheritdoc/>
    public override TimeSpan Spin => _spin;

    /// <inheritdoc/>
    public override ClockSignal CreateSignal() => new RealTimeSignal(this);

    /// <inheritdoc/>
    public override IDisposable Participate(string name = "participant") => NoParticipation.Instance;

    /// <inheritdoc/>
    internal override ClockParticipant? AddParticipant(string name) => null;

    /// <inheritdoc/>
    private protected override bool WaitUntilCore(long deadline, ClockSignal? signal) => WaitSpinning(deadline, signal, _spinNs, out _);

    /// <inheritdoc/>
    private protected override bool WaitUntilSpinningCore(long deadline, ClockSignal? signal, long spinNs, out long overshootNs) =>
        WaitSpinning(deadline, signal, spinNs, out overshootNs);

    /// <summary>
    /// Sleeps until <paramref name="spinNs"/> before the deadline, then spins; the signal ends it
    /// early. <paramref name="overshootNs"/>: how late the last timed sleep woke (-1 without one).
    /// </summary>
    private bool WaitSpinning(long deadline, ClockSignal? signal, long spinNs, out long overshootNs)
    {
        var s = (RealTimeSignal?)signal;
        overshootNs = -1;
        long sleptUntil = long.MinValue;
        while (true)
        {
            if (s is not null && s.IsSet)
            {
                return true;
            }

            long now = Timestamp;
            if (sleptUntil != long.MinValue && now >= sleptUntil)
            {
                overshootNs = now - sleptUntil; // woke at or after the time it slept to (an early return sleeps again)
            }

            if (now >= deadline)
            {
                return false;
            }

            long sleepUntil = deadline == long.MaxValue ? long.MaxValue : deadline - spinNs;
            if (now < sleepUntil)
            {
                SleepUntil(sleepUntil, s);
                sleptUntil = sleepUntil;
                continue;
            }

            // Spin the last stretch, watching the signal.
            while (Timestamp < deadline)
            {
                if (s is not null && s.IsSet)
                {
                    return true;
                }

                Thread.SpinWait(8);
            }

            return s is not null && s.IsSet;
        }
    }

    /// <summary>Sleeps until about <paramref name="until"/> or until the signal is set; may return early.</summary>
    private void SleepUntil(long until, RealTimeSignal? s)
    {
        if (_native)
        {
            int[] word = s?.Word ?? (t_idleWord ??= GC.AllocateArray<int>(1, pinned: true));
            fixed (int* p = word)
            {
                // Sleeps only while the word is 0 (not set); a Set in between returns at once.
                LinuxNative.FutexWaitUntil(p, 0, until);
            }

            return;
        }

        long remaining = until == long.MaxValue ? long.MaxValue : until - Timestamp;
        if (remaining > FallbackSpinNs || until == long.MaxValue)
        {
            int ms = until == long.MaxValue ? -1 : (int)Math.Min(int.MaxValue, (remaining - FallbackSpinNs) / NanosecondsPerMillisecond);
            if (s is not null)
            {
                s.Fallback.Wait(ms);
            }
            else if (ms > 0)
            {
                using var never = new ManualResetEventSlim(false);
                never.Wait(ms);
            }
        }
        else
        {
            Thread.SpinWait(64);
        }
    }

    /// <summary>A signal backed by a pinned futex word (and a managed event off Linux).</summary>
    private sealed class RealTimeSignal : ClockSignal
    {
        /// <summary>Whether the clock uses the futex calls (else the fallback event).</summary>
        private readonly bool _native;

        public RealTimeSignal(RealTimeClock clock)
            : base(clock)
        {
            _native = clock._native;

            // Made before anyone can wait or set, so no wake-up can be lost between the two.
            Fallback = _native ? null! : new ManualResetEventSlim(false);
        }

        /// <summary>The futex word: 1 when set. Pinned, so its address is stable.</summary>
        public int[] Word { get; } = GC.AllocateArray<int>(1, pinned: true);

        /// <summary>The event used off Linux (null on Linux, where the futex word is enough).</summary>
        public ManualResetEventSlim Fallback { get; }

        public override bool IsSet => Volatile.Read(ref Word[0]) != 0;

        private protected override void SetCore()
        {
            if (Interlocked.Exchange(ref Word[0], 1) != 0)
            {
                return;
            }

            if (_native)
            {
                fixed (int* p = Word)
                {
                    LinuxNative.FutexWakeAll(p);
                }
            }
            else
            {
                Fallback.Set();
            }
        }

        private protected override void ResetCore()
        {
            Volatile.Write(ref Word[0], 0);
            if (!_native)
            {
                Fallback.Reset();
            }
        }
    }
}

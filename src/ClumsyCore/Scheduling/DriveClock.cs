namespace ClumsyCore;

/// <summary>
/// The time source and waiting primitive of the DriveTask engine: a precise real-time clock
/// (<see cref="RealTime"/>, <see cref="CreateRealTime(TimeSpan)"/>) or a
/// <see cref="VirtualClock"/> for simulation and tests.
/// </summary>
/// <remarks>
/// <para>Timestamps are nanoseconds on a monotonic time line private to the clock; only
/// differences between two timestamps of the same clock mean anything.</para>
/// <para>Every member is safe to call from any thread. A wait returns when its deadline is
/// reached or its <see cref="ClockSignal"/> is set, whichever comes first.</para>
/// <para>On a virtual clock time moves only when every participating thread is waiting on
/// the clock (see <see cref="VirtualClock"/>); on a real-time clock
/// <see cref="Participate"/> does nothing.</para>
/// </remarks>
public abstract class DriveClock
{
    /// <summary>Nanoseconds per millisecond.</summary>
    public const long NanosecondsPerMillisecond = 1_000_000;

    /// <summary>The default precise real-time clock: absolute-deadline sleep, no spin.</summary>
    public static DriveClock RealTime { get; } = new RealTimeClock(TimeSpan.Zero);

    /// <summary>The shared <see cref="TimeProvider"/> view, made on first use.</summary>
    private DriveClockTimeProvider? _timeProvider;

    private protected DriveClock()
    {
    }

    /// <summary>
    /// Creates a real-time clock that sleeps until <paramref name="spin"/> before each deadline
    /// and then spins, trading CPU time for lower wake-up lateness.
    /// </summary>
    /// <param name="spin">How long before a deadline to stop sleeping and spin; 0 to 2 ms.</param>
    /// <returns>A real-time clock.</returns>
    /// <exception cref="ArgumentOutOfRangeException"><paramref name="spin"/> is negative or over 2 ms.</exception>
    public static DriveClock CreateRealTime(TimeSpan spin)
    {
        if (spin < TimeSpan.Zero || spin > TimeSpan.FromMilliseconds(2))
        {
            throw new ArgumentOutOfRangeException(nameof(spin), spin, "The spin before a deadline must be between 0 and 2 ms.");
        }

        return new RealTimeClock(spin);
    }

    /// <summary>Creates a virtual clock starting at timestamp 0.</summary>
    /// <returns>A new virtual clock.</returns>
    public static VirtualClock CreateVirtual() => new();

    /// <summary>The current time of this clock, in nanoseconds.</summary>
    public abstract long Timestamp { get; }

    /// <summary>Whether this is a virtual clock, whose time moves only when its participants wait.</summary>
    public abstract bool IsVirtual { get; }

    /// <summary>How long before each deadline a real-time clock spins instead of sleeping; zero for a virtual clock.</summary>
    public virtual TimeSpan Spin => TimeSpan.Zero;

    /// <summary>
    /// This clock as a <see cref="TimeProvider"/>, for code that speaks <see cref="TimeProvider"/>:
    /// timestamps in this clock's nanoseconds and, on a virtual clock, timers that fire when virtual
    /// time reaches them (see <see cref="DriveClockTimeProvider"/>).
    /// </summary>
    /// <returns>The same view every call (one per clock).</returns>
    public DriveClockTimeProvider AsTimeProvider()
    {
        DriveClockTimeProvider? view = Volatile.Read(ref _timeProvider);
        if (view is null)
        {
            Interlocked.CompareExchange(ref _timeProvider, new DriveClockTimeProvider(this), null);
            view = Volatile.Read(ref _timeProvider)!;
        }

        return view;
    }

    /// <summary>Creates a signal that threads can wait for on this clock.</summary>
    /// <returns>A new signal, not set.</returns>
    public abstract ClockSignal CreateSignal();

    /// <summary>
    /// Blocks the calling thread until <see cref="Timestamp"/> reaches <paramref name="deadline"/>
    /// or <paramref name="signal"/> is set.
    /// </summary>
    /// <param name="deadline">Absolute timestamp in nanoseconds; <see cref="long.MaxValue"/> waits for the signal only.</param>
    /// <param name="signal">A signal created by this clock, or null to wait for the deadline only.</param>
    /// <returns>True when the signal is set (checked first), false when the deadline was reached.</returns>
    /// <exception cref="ArgumentException">The signal belongs to another clock, or there is neither signal nor finite deadline.</exception>
    public bool WaitUntil(long deadline, ClockSignal? signal)
    {
        ThrowIfBadWait(deadline, signal);
        return WaitUntilCore(deadline, signal);
    }

    /// <summary>
    /// Waits like <see cref="WaitUntil"/>, finishing the wait with a spin of <paramref name="spinNs"/>
    /// before the deadline where the clock can (the real-time clock); others ignore the spin.
    /// </summary>
    internal bool WaitUntilSpinning(long deadline, ClockSignal? signal, long spinNs) => WaitUntilSpinning(deadline, signal, spinNs, out _);

    /// <summary>
    /// As <see cref="WaitUntilSpinning(long, ClockSignal?, long)"/>, and says how late the operating
    /// system woke the thread from its last timed sleep (the overshoot a spin has to cover), or -1
    /// when it did not sleep to a time (a virtual clock, a wait already within its spin, a signal).
    /// </summary>
    internal bool WaitUntilSpinning(long deadline, ClockSignal? signal, long spinNs, out long overshootNs)
    {
        ThrowIfBadWait(deadline, signal);
        return WaitUntilSpinningCore(deadline, signal, spinNs, out overshootNs);
    }

    /// <summary>The wait of <see cref="WaitUntilSpinning(long, ClockSignal?, long, out long)"/>, arguments checked; by default the spin is ignored and nothing is measured.</summary>
    private protected virtual bool WaitUntilSpinningCore(long deadline, ClockSignal? signal, long spinNs, out long overshootNs)
    {
        overshootNs = -1;
        return WaitUntilCore(deadline, signal);
    }

    /// <summary>Refuses a signal of another clock, and a wait that could never end.</summary>
    private void ThrowIfBadWait(long deadline, ClockSignal? signal)
    {
        if (signal is not null && !ReferenceEquals(signal.Clock, this))
        {
            throw new ArgumentException("The signal was created by another clock.", nameof(signal));
        }

        if (signal is null && deadline == long.MaxValue)
        {
            throw new ArgumentException("Waiting forever with no signal would never return.", nameof(deadline));
        }
    }

    /// <summary>Blocks until <paramref name="signal"/> is set.</summary>
    /// <param name="signal">A signal created by this clock.</param>
    public void Wait(ClockSignal signal)
    {
        ArgumentNullException.ThrowIfNull(signal);
        WaitUntil(long.MaxValue, signal);
    }

    /// <summary>Blocks the calling thread for <paramref name="duration"/> of this clock's time.</summary>
    /// <param name="duration">Zero or more.</param>
    /// <exception cref="ArgumentOutOfRangeException"><paramref name="duration"/> is negative.</exception>
    /// <remarks>On a virtual clock this is how a movement or a test "takes time": the wait lets virtual time move.</remarks>
    public void Sleep(TimeSpan duration)
    {
        ArgumentOutOfRangeException.ThrowIfLessThan(duration, TimeSpan.Zero);
        long deadline = SaturatingAdd(Timestamp, ToNanoseconds(duration));
        if (deadline == long.MaxValue)
        {
            deadline = long.MaxValue - 1;
        }

        WaitUntilCore(deadline, null);
    }

    /// <summary>
    /// Makes the calling thread a participant of this clock until the returned scope is disposed:
    /// on a virtual clock, time then stands still while this thread runs and moves only while it waits
    /// on the clock (a DriveTask's <c>Wait()</c> included). Does nothing on a real-time clock.
    /// </summary>
    /// <param name="name">A name for diagnostics.</param>
    /// <returns>The participation; dispose it on the same thread.</returns>
    public abstract IDisposable Participate(string name = "participant");

    /// <summary>
    /// Starts a background thread that takes part in this clock from its first instruction: on a
    /// virtual clock it is registered before it starts, so no time passes without it.
    /// </summary>
    /// <param name="name">The thread's name.</param>
    /// <param name="body">What the thread runs.</param>
    /// <returns>The started thread.</returns>
    public Thread StartThread(string name, Action body)
    {
        ArgumentNullException.ThrowIfNull(name);
        ArgumentNullException.ThrowIfNull(body);
        ClockParticipant? participant = AddParticipant(name);
        var thread = new Thread(() =>
        {
            participant?.Attach();
            try
            {
                body();
            }
            finally
            {
                participant?.Leave();
            }
        })
        {
            IsBackground = true,
            Name = name,
        };
        try
        {
            thread.Start();
        }
        catch
        {
            participant?.Leave();
            throw;
        }

        return thread;
    }

    /// <summary>Converts a duration to nanoseconds, saturating: a duration beyond about ±292 years is <see cref="long.MaxValue"/> (or <see cref="long.MinValue"/>) nanoseconds, never a product that overflowed to the other sign.</summary>
    /// <param name="duration">The duration.</param>
    /// <returns>Nanoseconds.</returns>
    public static long ToNanoseconds(TimeSpan duration) =>
        duration.Ticks > long.MaxValue / 100 ? long.MaxValue : duration.Ticks < long.MinValue / 100 ? long.MinValue : duration.Ticks * 100;

    /// <summary>Converts nanoseconds to a duration (rounded down to 100 ns).</summary>
    /// <param name="nanoseconds">Nanoseconds.</param>
    /// <returns>The duration.</returns>
    public static TimeSpan ToTimeSpan(long nanoseconds) => TimeSpan.FromTicks(nanoseconds / 100);

    /// <summary>Registers a participant for a thread that <em>another</em> thread is about to start.</summary>
    /// <param name="name">A name for diagnostics.</param>
    /// <returns>The participant (the new thread calls <see cref="ClockParticipant.Attach"/> first), or null on a real-time clock.</returns>
    internal abstract ClockParticipant? AddParticipant(string name);

    /// <summary>The clock-specific wait; arguments already checked.</summary>
    private protected abstract bool WaitUntilCore(long deadline, ClockSignal? signal);

    /// <summary>Adds without overflowing.</summary>
    internal static long SaturatingAdd(long a, long b)
    {
        long r = unchecked(a + b);
        return ((a ^ r) & (b ^ r)) < 0 ? (b > 0 ? long.MaxValue : long.MinValue) : r;
    }
}

namespace ClumsyCore;

/// <summary>
/// A <see cref="TimeProvider"/> view of a <see cref="DriveClock"/>, for code that speaks
/// <see cref="TimeProvider"/> (<c>Task.Delay(TimeSpan, TimeProvider)</c>, <c>PeriodicTimer</c>,
/// <c>CancellationTokenSource(TimeSpan, TimeProvider)</c>, <c>Stopwatch</c>-style timestamps): on a
/// <see cref="VirtualClock"/> its time is the virtual time and its timers fire when virtual time reaches them.
/// </summary>
/// <remarks>
/// <para><b>Timestamps.</b> <see cref="GetTimestamp"/> is <see cref="DriveClock.Timestamp"/>, in
/// nanoseconds (<see cref="TimestampFrequency"/> 10⁹), so a timestamp from this view and one from the
/// clock are the same number.</para>
/// <para><b>Wall time.</b> On a real-time clock <see cref="GetUtcNow"/> is the system's UTC time and
/// <see cref="LocalTimeZone"/> the system's. On a virtual clock it is <see cref="VirtualUtcStart"/>
/// plus the virtual time, and the local time zone is UTC, so a simulated run prints the same times on
/// every machine.</para>
/// <para><b>Timers.</b> On a real-time clock, <see cref="CreateTimer"/> gives the system's timers
/// (<see cref="TimeProvider.System"/>). On a virtual clock the timers are kept by this view and fired on
/// one thread of its own that takes part in the clock (started with the first timer, gone when no timer
/// is pending): a timer due at virtual time <c>t</c> fires when the clock reaches <c>t</c>, timers due at
/// the same instant fire in the order they were set, and while a callback runs virtual time stands
/// still, so a callback must not block outside the clock. A period of zero fires once. Callbacks run
/// in the execution context captured when the timer was created, as the system's timers do; an
/// exception thrown by a callback is not caught (as with the system's timers, it ends the process).</para>
/// <para><b>Threads.</b> Every member may be called from any thread.</para>
/// </remarks>
public sealed class DriveClockTimeProvider : TimeProvider
{
    /// <summary>Guards the virtual timers below.</summary>
    private readonly Lock _lock = new();

    /// <summary>Pending virtual timers, by (due, order set); stale entries (an older version) are skipped. Under <see cref="_lock"/>.</summary>
    private readonly PriorityQueue<(VirtualTimer Timer, long Version), (long Due, long Seq)> _timers = new();

    /// <summary>Wakes the timer thread when a timer is set earlier than it waits for.</summary>
    private readonly ClockSignal? _wake;

    /// <summary>The order in which timers were set, the tie-break between equal due times. Under <see cref="_lock"/>.</summary>
    private long _seq;

    /// <summary>Whether the timer thread runs. Under <see cref="_lock"/>.</summary>
    private bool _threadRunning;

    /// <summary>Creates a view of <paramref name="clock"/>.</summary>
    /// <param name="clock">The clock.</param>
    /// <param name="virtualUtcStart">
    /// For a virtual clock: the UTC time at its timestamp 0 (default <see cref="DateTimeOffset.UnixEpoch"/>).
    /// Must be null for a real-time clock, whose UTC time is the system's.
    /// </param>
    /// <exception cref="ArgumentNullException"><paramref name="clock"/> is null.</exception>
    /// <exception cref="ArgumentException"><paramref name="virtualUtcStart"/> is given for a real-time clock.</exception>
    /// <remarks><see cref="DriveClock.AsTimeProvider"/> gives one shared view per clock; a view of its own is needed only for another start time.</remarks>
    public DriveClockTimeProvider(DriveClock clock, DateTimeOffset? virtualUtcStart = null)
    {
        ArgumentNullException.ThrowIfNull(clock);
        if (!clock.IsVirtual && virtualUtcStart is not null)
        {
            throw new ArgumentException("A real-time clock's UTC time is the system's; a start time applies to a virtual clock only.", nameof(virtualUtcStart));
        }

        Clock = clock;
        VirtualUtcStart = clock.IsVirtual ? (virtualUtcStart ?? DateTimeOffset.UnixEpoch).ToUniversalTime() : null;
        _wake = clock.IsVirtual ? clock.CreateSignal() : null;
    }

    /// <summary>The clock this is a view of.</summary>
    public DriveClock Clock { get; }

    /// <summary>For a virtual clock, the UTC time at its timestamp 0; null for a real-time clock.</summary>
    public DateTimeOffset? VirtualUtcStart { get; }

    /// <summary>10⁹: timestamps are the clock's nanoseconds.</summary>
    public override long TimestampFrequency => 1_000_000_000;

    /// <summary>UTC on a virtual clock (its runs print the same times everywhere), the system's zone otherwise.</summary>
    public override TimeZoneInfo LocalTimeZone => Clock.IsVirtual ? TimeZoneInfo.Utc : System.LocalTimeZone;

    /// <summary>How many virtual timers are pending (set and not yet due, disposed or disabled); 0 on a real-time clock.</summary>
    public int PendingTimers
    {
        get
        {
            lock (_lock)
            {
                int n = 0;
                foreach ((var entry, _) in _timers.UnorderedItems)
                {
                    n += entry.Timer.IsCurrent(entry.Version) ? 1 : 0;
                }

                return n;
            }
        }
    }

    /// <summary>The clock's timestamp: <see cref="DriveClock.Timestamp"/>, in nanoseconds.</summary>
    /// <returns>The current timestamp.</returns>
    public override long GetTimestamp() => Clock.Timestamp;

    /// <summary>The current UTC time: the system's on a real-time clock, <see cref="VirtualUtcStart"/> plus the virtual time on a virtual one.</summary>
    /// <returns>The current UTC time.</returns>
    public override DateTimeOffset GetUtcNow() =>
        VirtualUtcStart is { } start ? start + DriveClock.ToTimeSpan(Clock.Timestamp) : System.GetUtcNow();

    /// <summary>Creates a timer on this clock's time (see the remarks of <see cref="DriveClockTimeProvider"/>).</summary>
    /// <param name="callback">What to call when the timer fires.</param>
    /// <param name="state">Passed to <paramref name="callback"/>.</param>
    /// <param name="dueTime">When to fire first, from now; <see cref="Timeout.InfiniteTimeSpan"/> for not yet.</param>
    /// <param name="period">The time between later firings; <see cref="Timeout.InfiniteTimeSpan"/> or zero to fire once.</param>
    /// <returns>The timer; dispose it to cancel it.</returns>
    /// <exception cref="ArgumentNullException"><paramref name="callback"/> is null.</exception>
    /// <exception cref="ArgumentOutOfRangeException"><paramref name="dueTime"/> or <paramref name="period"/> is negative (other than infinite).</exception>
    public override ITimer CreateTimer(TimerCallback callback, object? state, TimeSpan dueTime, TimeSpan period)
    {
        ArgumentNullException.ThrowIfNull(callback);
        ThrowIfBadTime(dueTime, nameof(dueTime));
        ThrowIfBadTime(period, nameof(period));
        if (!Clock.IsVirtual)
        {
            return System.CreateTimer(callback, state, dueTime, period);
        }

        var timer = new VirtualTimer(this, callback, state, ExecutionContext.Capture());
        Schedule(timer, dueTime, period);
        return timer;
    }

    /// <summary>Refuses a negative time other than <see cref="Timeout.InfiniteTimeSpan"/>.</summary>
    private static void ThrowIfBadTime(TimeSpan value, string name)
    {
        if (value < TimeSpan.Zero && value != Timeout.InfiniteTimeSpan)
        {
            throw new ArgumentOutOfRangeException(name, value, "A timer's due time and period must be zero or more, or Timeout.InfiniteTimeSpan.");
        }
    }

    /// <summary>Sets (or resets) a virtual timer; starts the timer thread if it does not run.</summary>
    private void Schedule(VirtualTimer timer, TimeSpan dueTime, TimeSpan period)
    {
        bool start = false;
        bool wake = false;
        lock (_lock)
        {
            long version = timer.Reset(period == Timeout.InfiniteTimeSpan ? 0 : DriveClock.ToNanoseconds(period));
            if (dueTime != Timeout.InfiniteTimeSpan)
            {
                long due = DriveClock.SaturatingAdd(Clock.Timestamp, DriveClock.ToNanoseconds(dueTime));
                _timers.Enqueue((timer, version), (Math.Min(due, long.MaxValue - 1), _seq++));
                start = !_threadRunning;
                wake = _threadRunning;
                _threadRunning = true;
            }
        }

        if (start)
        {
            Clock.StartThread("DriveClockTimeProvider.Timers", TimerLoop);
        }
        else if (wake)
        {
            _wake!.Set();
        }
    }

    /// <summary>Cancels a virtual timer.</summary>
    private void Cancel(VirtualTimer timer)
    {
        lock (_lock)
        {
            timer.Reset(0); // its queued entries go stale
        }
    }

    /// <summary>The timer thread: waits on the clock for the earliest timer, fires what is due, ends when none is pending.</summary>
    private void TimerLoop()
    {
        var due = new List<(VirtualTimer Timer, long Version)>();
        while (true)
        {
            _wake!.Reset();
            long next;
            lock (_lock)
            {
                long now = Clock.Timestamp;
                next = long.MaxValue;
                while (_timers.TryPeek(out (VirtualTimer Timer, long Version) entry, out (long Due, long Seq) key))
                {
                    if (!entry.Timer.IsCurrent(entry.Version))
                    {
                        _timers.Dequeue();
                        continue;
                    }

                    if (key.Due > now)
                    {
                        next = key.Due;
                        break;
                    }

                    _timers.Dequeue();
                    due.Add(entry);
                    if (entry.Timer.PeriodNs > 0)
                    {
                        // Periodic: the next firing is one period after this one was due, not after now.
                        long again = DriveClock.SaturatingAdd(key.Due, entry.Timer.PeriodNs);
                        _timers.Enqueue(entry, (Math.Min(again, long.MaxValue - 1), _seq++));
                    }
                    else
                    {
                        entry.Timer.Reset(0);
                    }
                }

                if (due.Count == 0 && next == long.MaxValue)
                {
                    _threadRunning = false; // a timer set from now on starts a new thread
                    return;
                }
            }

            if (due.Count > 0)
            {
                foreach ((VirtualTimer timer, _) in due)
                {
                    timer.Fire();
                }

                due.Clear();
                continue;
            }

            Clock.WaitUntil(next, _wake);
        }
    }

    /// <summary>A timer on a virtual clock.</summary>
    private sealed class VirtualTimer(DriveClockTimeProvider owner, TimerCallback callback, object? state, ExecutionContext? context) : ITimer
    {
        /// <summary>Bumped on every change; entries queued with an older version are stale. Under the owner's lock.</summary>
        private long _version;

        /// <summary>Whether the timer has been disposed.</summary>
        private volatile bool _disposed;

        /// <summary>The period in nanoseconds, 0 for once. Under the owner's lock.</summary>
        public long PeriodNs { get; private set; }

        public bool Change(TimeSpan dueTime, TimeSpan period)
        {
            ThrowIfBadTime(dueTime, nameof(dueTime));
            ThrowIfBadTime(period, nameof(period));
            if (_disposed)
            {
                return false;
            }

            owner.Schedule(this, dueTime, period);
            return true;
        }

        public void Dispose()
        {
            _disposed = true;
            owner.Cancel(this);
        }

        public ValueTask DisposeAsync()
        {
            Dispose();
            return ValueTask.CompletedTask;
        }

        /// <summary>Makes every queued entry stale and sets the period; returns the new version. Under the owner's lock.</summary>
        public long Reset(long periodNs)
        {
            PeriodNs = periodNs;
            return ++_version;
        }

        /// <summary>Whether an entry of <paramref name="version"/> is still this timer's live setting. Under the owner's lock.</summary>
        public bool IsCurrent(long version) => !_disposed && version == _version;

        /// <summary>Calls the callback in the captured execution context, unless the timer was disposed meanwhile.</summary>
        public void Fire()
        {
            if (_disposed)
            {
                return;
            }

            if (context is null)
            {
                callback(state);
            }
            else
            {
                ExecutionContext.Run(context, static s => { var t = (VirtualTimer)s!; t.Callback(t.State); }, this);
            }
        }

        private TimerCallback Callback => callback;

        private object? State => state;
    }
}

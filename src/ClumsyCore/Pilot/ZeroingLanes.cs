namespace ClumsyCore;

/// <summary>
/// Zeroes a pilot's writers side by side and waits for them with a bound: a writer whose
/// <see cref="IDriveWriter.Zero"/> may run code that is not Clumsy's (a foreign writer, a drive with
/// an <see cref="IDriveOutput"/>) is zeroed on a thread of its own (a lane), so one that hangs holds
/// up only its lane, every other writer is still zeroed, and the stopping thread (a <c>Stop()</c>,
/// the watchdog) always returns within the bound, with the hung writer reported.
/// </summary>
/// <remarks>
/// A plain <see cref="DObject"/> with no output is memory only and is zeroed on the stopping thread
/// itself, after the lanes were asked (no thread hop for the common case). A lane is a dedicated
/// background thread that sleeps until a zeroing is asked for (no pool: a starved thread pool must
/// not delay a stop). A lane still hung from an earlier zeroing is reported at once and not asked
/// again. Lanes are plain threads, not participants of a virtual clock: the stopping thread waits
/// for them in real time, during which a virtual clock stands still. Thread-safe.
/// </remarks>
internal sealed class ZeroingLanes : IDisposable
{
    private readonly string _pilot;
    private readonly Lock _lock = new();
    private Entry[] _entries = [];
    private bool _disposed;

    /// <summary>Creates the lanes of one pilot.</summary>
    /// <param name="pilot">The pilot's name, for thread names and errors.</param>
    public ZeroingLanes(string pilot) => _pilot = pilot;

    /// <summary>Adds <paramref name="writer"/>: zeroed inline when it is memory only, else on a lane of its own.</summary>
    /// <param name="writer">The writer.</param>
    /// <param name="inline">Whether its <c>Zero()</c> is Clumsy's own memory-only code.</param>
    public void Add(IDriveWriter writer, bool inline)
    {
        var entry = new Entry(writer);
        lock (_lock)
        {
            ObjectDisposedException.ThrowIf(_disposed, this);
            if (!inline)
            {
                entry.Lane = StartLane(writer);
            }

            _entries = [.. _entries, entry];
        }
    }

    /// <summary>From now on <paramref name="writer"/> is zeroed on a lane (it got an output).</summary>
    /// <param name="writer">A writer added before.</param>
    public void MoveToLane(IDriveWriter writer)
    {
        lock (_lock)
        {
            ObjectDisposedException.ThrowIf(_disposed, this);
            Entry? entry = Array.Find(_entries, e => ReferenceEquals(e.Writer, writer));
            if (entry is { Lane: null })
            {
                Volatile.Write(ref entry.Lane, StartLane(writer));
            }
        }
    }

    /// <summary>
    /// Zeroes every writer, all at once, and waits at most <paramref name="bound"/> (real time) for
    /// them; returns the failures (a writer that threw, or is still zeroing when the bound ran out),
    /// or null when every writer was zeroed.
    /// </summary>
    /// <param name="bound">How long to wait for the slowest writer.</param>
    /// <returns>One exception per writer that failed, or null.</returns>
    public List<Exception>? ZeroAll(TimeSpan bound)
    {
        Entry[] entries = Volatile.Read(ref _entries);
        if (entries.Length == 0)
        {
            return null;
        }

        long deadline = System.Diagnostics.Stopwatch.GetTimestamp() + (long)(bound.TotalSeconds * System.Diagnostics.Stopwatch.Frequency);
        var round = new Round(entries.Length);
        List<Exception>? failures = null;
        var lanes = new Lane?[entries.Length];
        List<int>? busy = null;
        for (int i = 0; i < entries.Length; i++)
        {
            lanes[i] = Volatile.Read(ref entries[i].Lane);
            if (lanes[i] is { Exited: true })
            {
                lanes[i] = null; // the pilot was disposed: zero it here, as a last resort
            }
            else if (lanes[i] is { } lane && !lane.TryPost(round, i))
            {
                (busy ??= []).Add(i); // zeroing for another stop right now, or hung: see below
            }
        }

        for (int i = 0; i < entries.Length; i++)
        {
            if (lanes[i] is null)
            {
                round.Complete(i, ZeroHere(entries[i].Writer));
            }
        }

        // A lane still busy with a concurrent stop's zeroing is waited for (within the bound) and asked
        // again, so this stop too returns only once that drive is zero; one that stays busy is hung.
        foreach (int i in busy ?? [])
        {
            if (!lanes[i]!.PostWhenIdle(round, i, deadline))
            {
                round.Skip(i);
                (failures ??= []).Add(new TimeoutException(
                    $"Pilot '{_pilot}': drive '{entries[i].Writer.Name}' is still inside an earlier Zero() that has not returned within {bound.TotalMilliseconds:0.###} ms; it was not zeroed again."));
            }
        }

        bool allDone = round.Wait(deadline);
        for (int i = 0; i < entries.Length; i++)
        {
            if (round.Skipped(i))
            {
                continue;
            }

            if (!allDone && !round.Done(i))
            {
                (failures ??= []).Add(new TimeoutException(
                    $"Pilot '{_pilot}': drive '{entries[i].Writer.Name}' did not finish Zero() within {bound.TotalMilliseconds:0.###} ms; every other drive was still zeroed."));
            }
            else if (round.Error(i) is { } error)
            {
                (failures ??= []).Add(new InvalidOperationException($"Pilot '{_pilot}': drive '{entries[i].Writer.Name}' failed to zero: {error.Message}", error));
            }
        }

        return failures;
    }

    /// <summary>Ends the lanes (a hung one is left to its writer: a background thread).</summary>
    public void Dispose()
    {
        Lane[] lanes;
        lock (_lock)
        {
            if (_disposed)
            {
                return;
            }

            _disposed = true;
            lanes = [.. _entries.Select(e => e.Lane).OfType<Lane>()];
        }

        foreach (Lane lane in lanes)
        {
            lane.Exit();
        }

        foreach (Lane lane in lanes)
        {
            lane.Join(TimeSpan.FromSeconds(1));
        }
    }

    /// <summary>Zeroes a writer on this thread; returns what it threw.</summary>
    private static Exception? ZeroHere(IDriveWriter writer)
    {
        try
        {
            writer.Zero();
            return null;
        }
        catch (Exception ex)
        {
            return ex;
        }
    }

    private Lane StartLane(IDriveWriter writer)
    {
        var lane = new Lane(writer, $"{_pilot}.zero.{writer.Name}");
        lane.Start();
        return lane;
    }

    /// <summary>A writer and, unless it is zeroed inline, its lane.</summary>
    private sealed class Entry(IDriveWriter writer)
    {
        public IDriveWriter Writer { get; } = writer;

        public Lane? Lane;
    }

    /// <summary>One zeroing of every writer: who has finished, and how.</summary>
    private sealed class Round
    {
        private readonly Exception?[] _errors;
        private readonly int[] _state; // 0 pending, 1 done, 2 skipped
        private readonly object _lock = new(); // Monitor.Wait needs a monitor
        private int _remaining;

        public Round(int n)
        {
            _errors = new Exception?[n];
            _state = new int[n];
            _remaining = n;
        }

        public void Complete(int i, Exception? error)
        {
            _errors[i] = error;
            Volatile.Write(ref _state[i], 1);
            Signal();
        }

        public void Skip(int i)
        {
            Volatile.Write(ref _state[i], 2);
            Signal();
        }

        /// <summary>Waits until every lane has answered or the Stopwatch timestamp <paramref name="end"/> has passed.</summary>
        public bool Wait(long end)
        {
            lock (_lock)
            {
                while (_remaining > 0)
                {
                    long left = end - System.Diagnostics.Stopwatch.GetTimestamp();
                    if (left <= 0)
                    {
                        return false;
                    }

                    Monitor.Wait(_lock, TimeSpan.FromSeconds((double)left / System.Diagnostics.Stopwatch.Frequency));
                }

                return true;
            }
        }

        private void Signal()
        {
            lock (_lock)
            {
                if (--_remaining == 0)
                {
                    Monitor.PulseAll(_lock);
                }
            }
        }

        public bool Done(int i) => Volatile.Read(ref _state[i]) == 1;

        public bool Skipped(int i) => Volatile.Read(ref _state[i]) == 2;

        public Exception? Error(int i) => Done(i) ? _errors[i] : null;
    }

    /// <summary>A writer's own zeroing thread.</summary>
    private sealed class Lane(IDriveWriter writer, string name)
    {
        private readonly object _gate = new(); // Monitor.Wait needs a monitor
        private bool _requested;
        private readonly Thread _thread = new(static s => ((Lane)s!).Main(), maxStackSize: 256 * 1024) { IsBackground = true, Name = name };
        private Round? _round;
        private int _index;
        private int _busy;
        private volatile bool _exit;

        public IDriveWriter Writer { get; } = writer;

        /// <summary>Whether the lane's thread has ended or is ending (the pilot was disposed).</summary>
        public bool Exited => _exit;

        public void Start() => _thread.UnsafeStart(this);

        /// <summary>Asks for one zeroing; false if the lane is still busy with an earlier one.</summary>
        public bool TryPost(Round round, int index)
        {
            if (_exit || Interlocked.CompareExchange(ref _busy, 1, 0) != 0)
            {
                return false;
            }

            _round = round;
            _index = index;
            Wake();
            return true;
        }

        /// <summary>Waits (until the Stopwatch timestamp <paramref name="deadline"/>) for the zeroing in flight to end, then posts.</summary>
        public bool PostWhenIdle(Round round, int index, long deadline)
        {
            lock (_gate)
            {
                while (Volatile.Read(ref _busy) != 0 && !_exit)
                {
                    long left = deadline - System.Diagnostics.Stopwatch.GetTimestamp();
                    if (left <= 0)
                    {
                        return false;
                    }

                    Monitor.Wait(_gate, TimeSpan.FromSeconds((double)left / System.Diagnostics.Stopwatch.Frequency));
                }
            }

            return TryPost(round, index);
        }

        public void Exit()
        {
            _exit = true;
            Wake();
        }

        public void Join(TimeSpan bound) => _thread.Join(bound);

        private void Wake()
        {
            lock (_gate)
            {
                _requested = true;
                Monitor.PulseAll(_gate); // all: a PostWhenIdle waiter shares this monitor with the lane's thread
            }
        }

        private void Main()
        {
            // The watchdog's priority: a zeroing must not wait behind a SCHED_FIFO loop spinning in MoveNext().
            ThreadTuning.ApplyWatchdog();
            while (true)
            {
                lock (_gate)
                {
                    while (!_requested)
                    {
                        Monitor.Wait(_gate);
                    }

                    _requested = false;
                }

                if (_round is not { } round)
                {
                    if (_exit)
                    {
                        return;
                    }

                    continue;
                }

                int index = _index; // read before the lane is free again
                Exception? error = ZeroHere(Writer);
                _round = null;
                lock (_gate)
                {
                    Volatile.Write(ref _busy, 0);
                    Monitor.PulseAll(_gate); // a concurrent stop may be waiting to post (PostWhenIdle)
                }

                round.Complete(index, error);
                if (_exit)
                {
                    return;
                }
            }
        }
    }
}

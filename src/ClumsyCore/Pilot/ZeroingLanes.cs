namespace ClumsyCore;

/// <summary>
/// Zeroes a pilot's writers side by side, each on a thread of its own, and waits for them with a
/// bound: a writer whose <see cref="IDriveWriter.Zero"/> hangs holds up only its own lane, so every
/// other writer is still zeroed, and the stopping thread (a <c>Stop()</c>, the watchdog) always
/// returns within the bound, with the hung writer reported.
/// </summary>
/// <remarks>
/// A lane is a dedicated background thread, created when its writer is registered, that sleeps until
/// a zeroing is asked for (no pool: a starved thread pool must not delay a stop). A lane still hung
/// from an earlier zeroing is reported at once and not asked again. Lanes are plain threads, not
/// participants of a virtual clock: the stopping thread waits for them in real time, during which a
/// virtual clock stands still. Thread-safe.
/// </remarks>
internal sealed class ZeroingLanes : IDisposable
{
    private readonly string _pilot;
    private readonly Lock _lock = new();
    private Lane[] _lanes = [];
    private bool _disposed;

    /// <summary>Creates the lanes of one pilot.</summary>
    /// <param name="pilot">The pilot's name, for thread names and errors.</param>
    public ZeroingLanes(string pilot) => _pilot = pilot;

    /// <summary>Starts a lane for <paramref name="writer"/>.</summary>
    /// <param name="writer">The writer.</param>
    public void Add(IDriveWriter writer)
    {
        var lane = new Lane(writer, $"{_pilot}.zero.{writer.Name}");
        lock (_lock)
        {
            ObjectDisposedException.ThrowIf(_disposed, this);
            _lanes = [.. _lanes, lane];
        }

        lane.Start();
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
        Lane[] lanes = Volatile.Read(ref _lanes);
        if (lanes.Length == 0)
        {
            return null;
        }

        var round = new Round(lanes.Length);
        List<Exception>? failures = null;
        for (int i = 0; i < lanes.Length; i++)
        {
            if (!lanes[i].TryPost(round, i))
            {
                round.Skip(i);
                (failures ??= []).Add(new TimeoutException(
                    $"Pilot '{_pilot}': drive '{lanes[i].Writer.Name}' is still inside an earlier Zero() that has not returned; it was not zeroed again."));
            }
        }

        bool allDone = round.Wait(bound);
        for (int i = 0; i < lanes.Length; i++)
        {
            if (round.Skipped(i))
            {
                continue;
            }

            if (!allDone && !round.Done(i))
            {
                (failures ??= []).Add(new TimeoutException(
                    $"Pilot '{_pilot}': drive '{lanes[i].Writer.Name}' did not finish Zero() within {bound.TotalMilliseconds:0.###} ms; every other drive was still zeroed."));
            }
            else if (round.Error(i) is { } error)
            {
                (failures ??= []).Add(new InvalidOperationException($"Pilot '{_pilot}': drive '{lanes[i].Writer.Name}' failed to zero: {error.Message}", error));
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
            lanes = _lanes;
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

    /// <summary>One zeroing of every lane: who has finished, and how.</summary>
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

        /// <summary>Waits until every lane has answered or <paramref name="bound"/> has passed (real time).</summary>
        public bool Wait(TimeSpan bound)
        {
            long end = System.Diagnostics.Stopwatch.GetTimestamp() + (long)(bound.TotalSeconds * System.Diagnostics.Stopwatch.Frequency);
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

        public void Start() => _thread.UnsafeStart(this);

        /// <summary>Asks for one zeroing; false if the lane is still busy with an earlier one.</summary>
        public bool TryPost(Round round, int index)
        {
            if (Interlocked.CompareExchange(ref _busy, 1, 0) != 0)
            {
                return false;
            }

            _round = round;
            _index = index;
            Wake();
            return true;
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
                Monitor.Pulse(_gate);
            }
        }

        private void Main()
        {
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

                if (_exit)
                {
                    return;
                }

                Round round = _round!;
                Exception? error = null;
                try
                {
                    Writer.Zero();
                }
                catch (Exception ex)
                {
                    error = ex;
                }

                _round = null;
                Volatile.Write(ref _busy, 0);
                round.Complete(_index, error);
            }
        }
    }
}

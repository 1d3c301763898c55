using System.Diagnostics;

namespace ClumsyCore;

/// <summary>
/// A clock whose time moves only when every participating thread is waiting on it, jumping
/// straight to the earliest pending deadline: a two-minute mission runs in a fraction of a
/// second and gives the same result every run.
/// </summary>
/// <remarks>
/// <para><b>Participants.</b> Threads that the engine starts for a DriveTask, the pilot's
/// watchdog and simulator threads take part automatically; any other thread joins with
/// <see cref="DriveClock.Participate"/>. Participants run one at a time: the clock hands a
/// baton to one participant, which runs until it waits on the clock (or leaves); the clock then
/// wakes the next one. Waiters released at the same instant run in a fixed order (the order in
/// which they became ready; deadline ties by registration order), which makes runs
/// deterministic.</para>
/// <para><b>Holding time still.</b> A participant busy or blocked outside the clock (a real
/// <c>Thread.Sleep</c>, a lock, I/O) holds time still and keeps the other participants waiting;
/// to take virtual time, wait on the clock (<see cref="DriveClock.Sleep"/>). Never wait on the
/// clock while holding a lock another participant needs.</para>
/// <para><b>Other threads.</b> A thread that is not a participant runs freely beside the
/// participants; when it waits on the clock it takes part for the duration of that wait only.
/// Its actions are not ordered with theirs, so a deterministic test drives everything from a
/// participating thread.</para>
/// </remarks>
public sealed class VirtualClock : DriveClock
{
    /// <summary>The participant the current thread is, if any (of any virtual clock).</summary>
    [ThreadStatic]
    private static Participant? t_current;

    /// <summary>Guards all scheduling state below.</summary>
    private readonly Lock _lock = new();

    /// <summary>Participants waiting with a finite deadline, keyed by (deadline, registration order); stale entries are skipped.</summary>
    private readonly PriorityQueue<TimedEntry, (long Deadline, long Seq)> _timed = new();

    /// <summary>Participants ready to run, in the order they became ready; stale entries are skipped.</summary>
    private readonly Queue<Participant> _ready = new();

    /// <summary>The current time in nanoseconds.</summary>
    private long _now;

    /// <summary>The next registration number.</summary>
    private long _nextSeq;

    /// <summary>The participant that holds the baton, or null when none runs.</summary>
    private Participant? _holder;

    /// <summary>Number of participants that have not left.</summary>
    private int _live;

    /// <summary>Number of times time moved forward.</summary>
    private long _advances;

    internal VirtualClock()
    {
    }

    /// <inheritdoc/>
    public override long Timestamp => Volatile.Read(ref _now);

    /// <inheritdoc/>
    public override bool IsVirtual => true;

    /// <summary>The current virtual time since the clock was created.</summary>
    public TimeSpan Now => ToTimeSpan(Timestamp);

    /// <summary>How many participating threads have not left yet.</summary>
    public int ParticipantCount
    {
        get
        {
            lock (_lock)
            {
                return _live;
            }
        }
    }

    /// <summary>How many times virtual time has jumped forward.</summary>
    public long Advances => Interlocked.Read(ref _advances);

    /// <inheritdoc/>
    public override ClockSignal CreateSignal() => new VirtualSignal(this);

    /// <inheritdoc/>
    public override IDisposable Participate(string name = "participant")
    {
        if (t_current is { } existing)
        {
            if (ReferenceEquals(existing.Clock, this))
            {
                return NoParticipation.Instance;
            }

            throw new InvalidOperationException(
                $"This thread already takes part in another virtual clock as '{existing.Name}'.");
        }

        var p = (Participant)AddParticipant(name)!;
        p.Attach();
        return new Scope(p);
    }

    /// <inheritdoc/>
    internal override ClockParticipant? AddParticipant(string name)
    {
        lock (_lock)
        {
            var p = new Participant(this, name, _nextSeq++);
            _live++;
            MakeReady(p);
            DispatchIfIdle();
            return p;
        }
    }

    /// <inheritdoc/>
    private protected override bool WaitUntilCore(long deadline, ClockSignal? signal)
    {
        var vs = (VirtualSignal?)signal;
        Participant? me = t_current;
        if (me is null || !ReferenceEquals(me.Clock, this))
        {
            return WaitAsVisitor(deadline, vs);
        }

        Debug.Assert(ReferenceEquals(_holder, me), "A participant runs only while it holds the baton.");
        Participant? next;
        lock (_lock)
        {
            if (EndsAtOnce(deadline, vs, out bool signaled))
            {
                return signaled;
            }

            Park(me, deadline, vs);
            _holder = null;
            next = Dispatch();
        }

        if (!ReferenceEquals(next, me))
        {
            next?.Gate.Release();
            me.Gate.Wait();
        }

        return me.WokenBySignal;
    }

    /// <summary>Whether a wait is over before it starts: its signal is set, or its deadline has come. Under the lock.</summary>
    private bool EndsAtOnce(long deadline, VirtualSignal? vs, out bool signaled)
    {
        signaled = vs is not null && vs.IsSet;
        return signaled || deadline <= _now;
    }

    /// <summary>A thread that is not a participant takes part for the length of one wait.</summary>
    private bool WaitAsVisitor(long deadline, VirtualSignal? vs)
    {
        Participant p;
        Participant? next;
        lock (_lock)
        {
            if (EndsAtOnce(deadline, vs, out bool signaled))
            {
                return signaled;
            }

            p = new Participant(this, "visitor", _nextSeq++);
            _live++;
            Park(p, deadline, vs);
            next = _holder is null ? Dispatch() : null;
        }

        next?.Gate.Release();
        p.Gate.Wait();
        bool woken = p.WokenBySignal;
        p.LeaveCore();
        return woken;
    }

    /// <summary>Puts <paramref name="p"/> to wait. Under the lock.</summary>
    private void Park(Participant p, long deadline, VirtualSignal? vs)
    {
        p.State = ParticipantState.Waiting;
        p.WokenBySignal = false;
        p.Version++;
        p.WaitSignal = vs;
        if (deadline != long.MaxValue)
        {
            _timed.Enqueue(new TimedEntry(p, p.Version), (deadline, p.Seq));
        }

        vs?.AddWaiter(p);
    }

    /// <summary>Marks <paramref name="p"/> ready to run. Under the lock.</summary>
    private void MakeReady(Participant p)
    {
        p.State = ParticipantState.Ready;
        p.Version++;
        _ready.Enqueue(p);
    }

    /// <summary>Wakes a waiter because its signal was set. Under the lock.</summary>
    internal void WakeBySignal(Participant p, VirtualSignal s)
    {
        if (p.State == ParticipantState.Waiting && ReferenceEquals(p.WaitSignal, s))
        {
            p.WaitSignal = null;
            p.WokenBySignal = true;
            MakeReady(p);
        }
    }

    /// <summary>If nobody holds the baton, hands it on and releases that thread. Under the lock.</summary>
    internal void DispatchIfIdle()
    {
        if (_holder is null)
        {
            Dispatch()?.Gate.Release();
        }
    }

    /// <summary>
    /// Chooses the next participant to run and makes it the holder, advancing time when none is
    /// ready. Returns it (the caller releases its gate unless it is the caller itself), or null
    /// when every participant waits for a signal. Under the lock, with no holder.
    /// </summary>
    private Participant? Dispatch()
    {
        Debug.Assert(_holder is null, "Dispatch needs the baton to be free.");
        while (true)
        {
            while (_ready.TryDequeue(out Participant? p))
            {
                if (p.State == ParticipantState.Ready)
                {
                    p.State = ParticipantState.Running;
                    _holder = p;
                    return p;
                }
            }

            if (!AdvanceToNextDeadline())
            {
                return null;
            }
        }
    }

    /// <summary>Moves time to the earliest live deadline and readies everyone due then. Under the lock.</summary>
    private bool AdvanceToNextDeadline()
    {
        while (_timed.TryPeek(out TimedEntry entry, out (long Deadline, long Seq) key))
        {
            if (!entry.IsLive)
            {
                _timed.Dequeue();
                continue;
            }

            if (key.Deadline > _now)
            {
                Volatile.Write(ref _now, key.Deadline);
                _advances++;
            }

            long due = _now;
            while (_timed.TryPeek(out entry, out key) && key.Deadline <= due)
            {
                _timed.Dequeue();
                if (entry.IsLive)
                {
                    Participant p = entry.Participant;
                    p.WaitSignal?.RemoveWaiter(p);
                    p.WaitSignal = null;
                    MakeReady(p);
                }
            }

            return true;
        }

        return false;
    }

    /// <summary>The states of a participant.</summary>
    internal enum ParticipantState
    {
        /// <summary>Wants the baton.</summary>
        Ready,

        /// <summary>Holds the baton.</summary>
        Running,

        /// <summary>Waits for a deadline or a signal.</summary>
        Waiting,

        /// <summary>Has left.</summary>
        Gone,
    }

    /// <summary>One participating thread.</summary>
    internal sealed class Participant : ClockParticipant
    {
        public Participant(VirtualClock clock, string name, long seq)
        {
            Clock = clock;
            Name = name;
            Seq = seq;
        }

        /// <summary>The clock.</summary>
        public VirtualClock Clock { get; }

        /// <summary>The name, for diagnostics.</summary>
        public string Name { get; }

        /// <summary>Registration order, the tie-break between equal deadlines.</summary>
        public long Seq { get; }

        /// <summary>Released once each time this participant is given the baton.</summary>
        public BatonGate Gate { get; } = new();

        /// <summary>The scheduling state. Under the clock's lock.</summary>
        public ParticipantState State { get; set; }

        /// <summary>Bumped on every state change, so queued entries from an older wait go stale.</summary>
        public long Version { get; set; }

        /// <summary>The signal it waits for, if any. Under the clock's lock.</summary>
        public VirtualSignal? WaitSignal { get; set; }

        /// <summary>Whether the last wait ended because its signal was set.</summary>
        public bool WokenBySignal { get; set; }

        /// <inheritdoc/>
        public override void Attach()
        {
            t_current = this;
            Gate.Wait();
        }

        /// <inheritdoc/>
        public override void Leave()
        {
            if (ReferenceEquals(t_current, this))
            {
                t_current = null;
            }

            LeaveCore();
        }

        /// <summary>Leaves and hands the baton on if this held it.</summary>
        public void LeaveCore()
        {
            VirtualClock c = Clock;
            lock (c._lock)
            {
                if (State == ParticipantState.Gone)
                {
                    return;
                }

                WaitSignal?.RemoveWaiter(this);
                WaitSignal = null;
                State = ParticipantState.Gone;
                Version++;
                c._live--;
                if (ReferenceEquals(c._holder, this))
                {
                    c._holder = null;
                    c.Dispatch()?.Gate.Release();
                }
            }
        }
    }

    /// <summary>
    /// Where a participant's thread waits for the baton: it spins briefly (the usual hand-back in a
    /// two-thread ping-pong arrives within microseconds), then sleeps on an event. Exactly one
    /// <see cref="Release"/> answers each <see cref="Wait"/>.
    /// </summary>
    [System.Diagnostics.CodeAnalysis.SuppressMessage("Design", "CA1001", Justification = "The event's WaitHandle is never read, so it holds no kernel handle to dispose.")]
    internal sealed class BatonGate
    {
        /// <summary>Spin rounds before sleeping (each a short pause), about 10–30 µs in all.</summary>
        private const int SpinRounds = 64;

        /// <summary>Where the thread sleeps after spinning.</summary>
        private readonly ManualResetEventSlim _event = new(false, 0);

        /// <summary>0 closed, 1 released, 2 a thread sleeps on <see cref="_event"/>.</summary>
        private int _state;

        /// <summary>Opens the gate for the one thread waiting (or about to wait) on it.</summary>
        public void Release()
        {
            if (Interlocked.Exchange(ref _state, 1) == 2)
            {
                _event.Set();
            }
        }

        /// <summary>Returns once the gate has been released, consuming the release.</summary>
        public void Wait()
        {
            for (int i = 0; i < SpinRounds; i++)
            {
                if (Volatile.Read(ref _state) == 1)
                {
                    Volatile.Write(ref _state, 0);
                    return;
                }

                Thread.SpinWait(16);
            }

            if (Interlocked.CompareExchange(ref _state, 2, 0) == 1)
            {
                Volatile.Write(ref _state, 0);
                return;
            }

            // Announced as sleeping: the release that follows sees 2 and sets the event, so wait for
            // that very Set (never skip it on seeing 1, or it would be left set and a later wait would spin).
            _event.Wait();
            _event.Reset();
            Volatile.Write(ref _state, 0);
        }
    }

    /// <summary>A queued deadline of one wait of a participant.</summary>
    private readonly record struct TimedEntry(Participant Participant, long Version)
    {
        /// <summary>Whether the participant still waits the wait this entry was queued for.</summary>
        public bool IsLive => Participant.State == ParticipantState.Waiting && Participant.Version == Version;
    }

    /// <summary>Ends a <see cref="DriveClock.Participate"/> scope.</summary>
    private sealed class Scope(Participant participant) : IDisposable
    {
        /// <summary>Whether the scope has ended.</summary>
        private int _disposed;

        public void Dispose()
        {
            if (Interlocked.Exchange(ref _disposed, 1) == 0)
            {
                participant.Leave();
            }
        }
    }

    /// <summary>A signal of a virtual clock.</summary>
    internal sealed class VirtualSignal : ClockSignal
    {
        /// <summary>The participants waiting for this signal. Under the clock's lock.</summary>
        private readonly List<Participant> _waiters = new(2);

        /// <summary>Whether the signal is set.</summary>
        private volatile bool _set;

        public VirtualSignal(VirtualClock clock)
            : base(clock)
        {
        }

        public override bool IsSet => _set;

        private VirtualClock Owner => (VirtualClock)Clock;

        private protected override void SetCore()
        {
            VirtualClock c = Owner;
            lock (c._lock)
            {
                if (_set)
                {
                    return;
                }

                _set = true;
                for (int i = 0; i < _waiters.Count; i++)
                {
                    c.WakeBySignal(_waiters[i], this);
                }

                _waiters.Clear();
                c.DispatchIfIdle();
            }
        }

        private protected override void ResetCore()
        {
            lock (Owner._lock)
            {
                _set = false;
            }
        }

        public void AddWaiter(Participant p) => _waiters.Add(p);

        public void RemoveWaiter(Participant p) => _waiters.Remove(p);
    }
}

namespace ClumsyCore;

/// <summary>Where a queue row (or one of its actions) is in its life.</summary>
public enum QueueItemState
{
    /// <summary>Queued, not started.</summary>
    Waiting,

    /// <summary>Running now.</summary>
    Running,

    /// <summary>Ran to its end without an exception.</summary>
    Done,

    /// <summary>Threw; the exception is in <see cref="QueueRowInfo.exception"/>.</summary>
    Failed,

    /// <summary>Never ran: an earlier action of its row failed, or the queue was stopped.</summary>
    Skipped,
}

/// <summary>
/// One action of a queue row: a name for the display and the work, usually one blocking DriveTask
/// (<see cref="Run"/>), or an asynchronous piece of work (<see cref="RunAsync"/>) that the queue awaits
/// without blocking anyone but its own thread.
/// </summary>
/// <remarks>
/// <para>A synchronous action runs on the queue's thread and ends when <see cref="Run"/> returns.</para>
/// <para>An asynchronous action is started on the queue's thread with a <see cref="CancellationToken"/>
/// that <see cref="SimpleAgvInterface.Stop"/> (and <see cref="SimpleAgvInterface.Dispose"/>) cancels; its
/// continuations run on the queue's thread too, unless the action leaves it (<c>ConfigureAwait(false)</c>,
/// <c>Task.Run</c>). The action ends when its task completes: a faulted task fails the row like an
/// exception thrown by a synchronous action, a cancelled one fails it with its
/// <see cref="OperationCanceledException"/>. When both are set, the queue runs <see cref="RunAsync"/>;
/// <see cref="Run"/> of an asynchronous action runs it to its end on the calling thread, blocking, with
/// a token that is never cancelled.</para>
/// </remarks>
/// <param name="Name">A name for progress displays and logs.</param>
/// <param name="Run">The work; runs on the queue's thread.</param>
public sealed record QueueAction(string Name, Action Run)
{
    /// <summary>The synchronous work (or the blocking form of <see cref="RunAsync"/>).</summary>
    private readonly Action _run = Run ?? throw new ArgumentNullException(nameof(Run));

    /// <summary>The asynchronous work, or null for a synchronous action.</summary>
    private readonly Func<CancellationToken, Task>? _runAsync;

    /// <summary>Makes an asynchronous action.</summary>
    /// <param name="name">A name for progress displays and logs.</param>
    /// <param name="runAsync">
    /// The work: started on the queue's thread with a token that <see cref="SimpleAgvInterface.Stop"/>
    /// cancels; must return a task (not null).
    /// </param>
    /// <exception cref="ArgumentNullException"><paramref name="name"/> or <paramref name="runAsync"/> is null.</exception>
    public QueueAction(string name, Func<CancellationToken, Task> runAsync)
        : this(name, Blocking(runAsync))
    {
        _runAsync = runAsync;
    }

    /// <summary>A name for progress displays and logs.</summary>
    public string Name { get; init; } = Name ?? throw new ArgumentNullException(nameof(Name));

    /// <summary>
    /// The work; runs on the queue's thread. For an asynchronous action, a blocking form of
    /// <see cref="RunAsync"/> (the queue never calls it). Setting it makes the action synchronous.
    /// </summary>
    public Action Run
    {
        get => _run;
        init
        {
            _run = value ?? throw new ArgumentNullException(nameof(value));
            _runAsync = null;
        }
    }

    /// <summary>
    /// The asynchronous work, or null for a synchronous action. Setting it makes the action
    /// asynchronous (and <see cref="Run"/> its blocking form).
    /// </summary>
    public Func<CancellationToken, Task>? RunAsync
    {
        get => _runAsync;
        init
        {
            ArgumentNullException.ThrowIfNull(value);
            _runAsync = value;
            _run = Blocking(value);
        }
    }

    /// <summary>Whether this is an asynchronous action (<see cref="RunAsync"/> is set).</summary>
    public bool IsAsync => _runAsync is not null;

    /// <summary>Makes an unnamed action.</summary>
    /// <param name="run">The work.</param>
    public static implicit operator QueueAction(Action run) => FromAction(run);

    /// <summary>Makes an unnamed asynchronous action.</summary>
    /// <param name="runAsync">The work; its token is cancelled by <see cref="SimpleAgvInterface.Stop"/>.</param>
    public static implicit operator QueueAction(Func<CancellationToken, Task> runAsync) => FromFunc(runAsync);

    /// <summary>Makes an unnamed action.</summary>
    /// <param name="run">The work.</param>
    /// <returns>The action, named "action".</returns>
    public static QueueAction FromAction(Action run)
    {
        ArgumentNullException.ThrowIfNull(run);
        return new QueueAction("action", run);
    }

    /// <summary>Makes an unnamed asynchronous action.</summary>
    /// <param name="runAsync">The work; its token is cancelled by <see cref="SimpleAgvInterface.Stop"/>.</param>
    /// <returns>The action, named "action".</returns>
    public static QueueAction FromFunc(Func<CancellationToken, Task> runAsync)
    {
        ArgumentNullException.ThrowIfNull(runAsync);
        return new QueueAction("action", runAsync);
    }

    /// <summary>The blocking form of an asynchronous action, for <see cref="Run"/>.</summary>
    private static Action Blocking(Func<CancellationToken, Task> runAsync)
    {
        ArgumentNullException.ThrowIfNull(runAsync);
        return () => (runAsync(CancellationToken.None) ?? throw new InvalidOperationException("The asynchronous action returned a null task.")).GetAwaiter().GetResult();
    }
}

/// <summary>A change in the queue: a row or an action started or ended.</summary>
/// <param name="Row">The row.</param>
/// <param name="ActionIndex">The action concerned, or -1 for the row itself.</param>
/// <param name="State">The new state.</param>
/// <param name="Timestamp">When, on the queue's clock.</param>
public sealed record QueueEvent(QueueRowInfo Row, int ActionIndex, QueueItemState State, long Timestamp);

/// <summary>
/// The live state of one queue row: state, running action, timing, the exception that ended it and
/// the <c>stopped_reason</c> of its last DriveTask.
/// </summary>
/// <remarks>Readable from any thread while the queue runs; each property is a consistent read.</remarks>
public sealed class QueueRowInfo
{
    /// <summary>Guards the mutable state.</summary>
    private readonly Lock _lock = new();

    /// <summary>Each action's state.</summary>
    private readonly QueueItemState[] _actionStates;

    /// <summary>The row's state.</summary>
    private QueueItemState _state;

    /// <summary>The running action's index, or -1.</summary>
    private int _current = -1;

    /// <summary>When the row started, or -1.</summary>
    private long _start = -1;

    /// <summary>When the row ended, or -1.</summary>
    private long _end = -1;

    /// <summary>What ended the row, if it failed.</summary>
    private Exception? _exception;

    /// <summary>The stopped_reason of its last DriveTask, or null if none ran.</summary>
    private int? _stoppedReason;

    /// <summary>Why it was skipped, if it was.</summary>
    private string? _skipReason;

    /// <summary>The safety stop that failed the row and halted the queue, if any.</summary>
    private StopReason? _safetyStop;

    /// <summary>When that safety stop was decided, or -1.</summary>
    private long _safetyStopTimestamp = -1;

    internal QueueRowInfo(int index, string name, IReadOnlyList<QueueAction> actions)
    {
        Index = index;
        Name = name;
        Actions = actions;
        _actionStates = new QueueItemState[actions.Count];
    }

    /// <summary>The row's position in the queue (0-based).</summary>
    public int Index { get; }

    /// <summary>The row's name.</summary>
    public string Name { get; }

    /// <summary>The row's actions, in order.</summary>
    public IReadOnlyList<QueueAction> Actions { get; }

    /// <summary>The row's state.</summary>
    public QueueItemState State
    {
        get
        {
            lock (_lock)
            {
                return _state;
            }
        }
    }

    /// <summary>The index of the action running now, or -1.</summary>
    public int CurrentAction
    {
        get
        {
            lock (_lock)
            {
                return _current;
            }
        }
    }

    /// <summary>When the row started, on the queue's clock; -1 if it has not.</summary>
    public long StartTimestamp
    {
        get
        {
            lock (_lock)
            {
                return _start;
            }
        }
    }

    /// <summary>When the row ended, on the queue's clock; -1 if it has not.</summary>
    public long EndTimestamp
    {
        get
        {
            lock (_lock)
            {
                return _end;
            }
        }
    }

    /// <summary>How long the row ran (so far, while running); zero if it has not started.</summary>
    public TimeSpan Duration
    {
        get
        {
            lock (_lock)
            {
                return _start < 0 ? TimeSpan.Zero : DriveClock.ToTimeSpan((_end < 0 ? _start : _end) - _start);
            }
        }
    }

    /// <summary>The exception that failed the row (the seed's <c>queueInfo[i].exception</c>), or null.</summary>
    public Exception? exception
    {
        get
        {
            lock (_lock)
            {
                return _exception;
            }
        }
    }

    /// <summary>The <c>stopped_reason</c> of the last DriveTask the row ran, or null if it ran none.</summary>
    public int? stopped_reason
    {
        get
        {
            lock (_lock)
            {
                return _stoppedReason;
            }
        }
    }

    /// <summary>Why the row was skipped, or null.</summary>
    public string? SkipReason
    {
        get
        {
            lock (_lock)
            {
                return _skipReason;
            }
        }
    }

    /// <summary>
    /// The safety stop that failed this row and halted the queue (<see cref="StopReason.Watchdog"/>,
    /// <see cref="StopReason.DriveStop"/>, or the reason of a stop whose drives failed to zero), or null.
    /// </summary>
    public StopReason? SafetyStop
    {
        get
        {
            lock (_lock)
            {
                return _safetyStop;
            }
        }
    }

    /// <summary>When the safety stop of <see cref="SafetyStop"/> was decided, on the queue's clock; -1 if none.</summary>
    public long SafetyStopTimestamp
    {
        get
        {
            lock (_lock)
            {
                return _safetyStopTimestamp;
            }
        }
    }

    /// <summary>Each action's state, in order (a copy).</summary>
    public IReadOnlyList<QueueItemState> ActionStates
    {
        get
        {
            lock (_lock)
            {
                return _actionStates.ToArray();
            }
        }
    }

    /// <summary>Formats the row for logs.</summary>
    /// <returns>Index, name, state.</returns>
    public override string ToString() => $"row {Index} '{Name}': {State}";

    internal void Start(long now)
    {
        lock (_lock)
        {
            _state = QueueItemState.Running;
            _start = now;
        }
    }

    internal void StartAction(int i)
    {
        lock (_lock)
        {
            _current = i;
            _actionStates[i] = QueueItemState.Running;
        }
    }

    internal void EndAction(int i, Exception? error, int? stoppedReason)
    {
        lock (_lock)
        {
            _current = -1;
            _actionStates[i] = error is null ? QueueItemState.Done : QueueItemState.Failed;
            if (stoppedReason is not null)
            {
                _stoppedReason = stoppedReason;
            }

            if (error is not null)
            {
                _exception = error;
                for (int j = i + 1; j < _actionStates.Length; j++)
                {
                    _actionStates[j] = QueueItemState.Skipped;
                }
            }
        }
    }

    internal void MarkSafetyStop(StopReason reason, long timestamp)
    {
        lock (_lock)
        {
            _safetyStop = reason;
            _safetyStopTimestamp = timestamp;
        }
    }

    internal void End(long now)
    {
        lock (_lock)
        {
            _state = _exception is null ? QueueItemState.Done : QueueItemState.Failed;
            _end = now;
        }
    }

    /// <summary>Marks a waiting row skipped; false if it was not waiting.</summary>
    internal bool Skip(string reason, long now)
    {
        lock (_lock)
        {
            if (_state != QueueItemState.Waiting)
            {
                return false;
            }

            _state = QueueItemState.Skipped;
            _skipReason = reason;
            _end = now;
            Array.Fill(_actionStates, QueueItemState.Skipped);
            return true;
        }
    }
}

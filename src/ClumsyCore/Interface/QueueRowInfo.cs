namespace ClumsyCore;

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

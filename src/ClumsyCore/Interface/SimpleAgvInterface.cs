using Microsoft.Extensions.Logging;

namespace ClumsyCore;

/// <summary>
/// The layer missions are programmed with: a queue of rows, each an ordered list of actions
/// (usually one blocking <see cref="DriveTask.WaitDriveTask(IEnumerable{bool})"/> each), run one row
/// after another on the queue's own thread, off the caller's thread.
/// </summary>
/// <remarks>
/// <para><b>Failures.</b> An exception in an action is recorded in
/// <c>queueInfo[i].exception</c> for its row, the rest of that row is skipped, and the queue goes on
/// with the next row.</para>
/// <para><b>Safety stops.</b> A DriveTask of an action stopped by the watchdog or <c>DriveStop</c>, or
/// one whose drives failed to zero, is a safety stop: the row fails (even if the action caught the
/// exception), the queue halts (<see cref="State"/> <see cref="QueueState.Halted"/>, the stop's reason
/// and time in the row's <see cref="QueueRowInfo.SafetyStop"/> and
/// <see cref="QueueRowInfo.SafetyStopTimestamp"/>), and no further row starts until the program calls
/// <see cref="Resume"/>: a vehicle never moves on by itself after a safety stop.</para>
/// <para><b>Control.</b> <see cref="Queue(QueueAction[])"/> appends, also while the queue runs.
/// <see cref="Pause"/> holds the queue before the next row starts; <see cref="Resume"/> lets it go on.
/// <see cref="Stop"/> stops the running DriveTask through the engine's stop path (drives zeroed), fails
/// the running row and marks every row that never ran as skipped: nothing queued disappears without a
/// trace. The queue stays usable: rows queued after a stop run normally.</para>
/// <para><b>Asynchronous actions.</b> An action may be a <c>Func&lt;CancellationToken, Task&gt;</c>
/// (<see cref="QueueAction(string, Func{CancellationToken, Task})"/>): the queue starts it on its thread
/// with a token that <see cref="Stop"/> and <see cref="Dispose"/> cancel (after the running DriveTask
/// has been stopped and the drives zeroed), runs its continuations on its thread, and goes on when the
/// task completes. A faulted or cancelled task fails the row as a thrown exception does, and a safety
/// stop of a DriveTask it started halts the queue, whichever thread started the task within the
/// action's flow. <see cref="WaitIdleAsync"/> waits for the queue without blocking a thread.</para>
/// <para><b>Threads.</b> Every public member may be called from any thread; none blocks except
/// <see cref="WaitIdle"/> and <see cref="Dispose"/>, which refuse to be called from the queue's own
/// thread (an action, a <see cref="Changed"/> handler), from the flow of an asynchronous action, or
/// from a DriveTask an action started: they would wait for themselves forever (and
/// <see cref="WaitIdleAsync"/> refuses the same callers). <see cref="Changed"/> is raised on the queue's
/// thread — except the Skipped events of <see cref="Stop"/>, raised on the thread that called it —
/// outside any lock; a handler that throws is logged and does not stop the queue. On a
/// <see cref="VirtualClock"/> the queue's thread takes part in the clock.</para>
/// </remarks>
public sealed class SimpleAgvInterface : IDisposable
{
    /// <summary>Guards the rows and the control flags.</summary>
    private readonly Lock _lock = new();

    /// <summary>Every row ever queued, in order.</summary>
    private readonly List<QueueRowInfo> _rows = [];

    /// <summary>Wakes the worker: a row was queued, the queue resumed, stopped or was disposed.</summary>
    private readonly ClockSignal _wake;

    /// <summary>Set while no row is waiting or running.</summary>
    private readonly ClockSignal _idle;

    /// <summary>Set by the worker as its last act.</summary>
    private readonly ClockSignal _exited;

    /// <summary>The worker thread.</summary>
    private readonly Thread _worker;

    /// <summary>Where to log.</summary>
    private readonly ILogger _logger;

    /// <summary>The index of the next row to consider.</summary>
    private int _next;

    /// <summary>Whether the queue holds before the next row.</summary>
    private bool _paused;

    /// <summary>Whether the queue has been disposed.</summary>
    private bool _disposed;

    /// <summary>Whether the running row must stop (set by <see cref="Stop"/>, cleared when the next row starts).</summary>
    private bool _abortRow;

    /// <summary>The DriveTask the running action started last, if any.</summary>
    private DriveTask? _runningTask;

    /// <summary>Why the queue was last stopped.</summary>
    private string _stopReason = "the queue was stopped";

    /// <summary>Every DriveTask the running action started (to see a safety stop the action swallowed).</summary>
    private readonly List<DriveTask> _actionTasks = [];

    /// <summary>The row whose safety stop halted the queue, or null when it is not halted.</summary>
    private QueueRowInfo? _haltedBy;

    /// <summary>Cancels the running asynchronous action's token (<see cref="Stop"/>); null when none runs. Under <see cref="_lock"/>.</summary>
    private CancellationTokenSource? _actionCts;

    /// <summary>
    /// The DriveTask observer that flows with the running asynchronous action (its identity marks the
    /// action's own work); null when none runs. Under <see cref="_lock"/>.
    /// </summary>
    private Action<DriveTask>? _flowObserver;

    /// <summary>Completed when the queue next becomes idle, for <see cref="WaitIdleAsync"/>. Under <see cref="_lock"/>.</summary>
    private TaskCompletionSource? _idleWaiters;

    /// <summary>Creates a queue on the clock of <paramref name="pilot"/> (default: <see cref="PilotBase.Default"/>, else real time).</summary>
    /// <param name="pilot">The vehicle whose clock the queue's thread follows; null for the default pilot.</param>
    /// <param name="logger">Where to log; null for nowhere.</param>
    public SimpleAgvInterface(PilotBase? pilot = null, ILogger? logger = null)
        : this((pilot ?? PilotBase.Default)?.Clock ?? DriveClock.RealTime, logger)
    {
    }

    /// <summary>Creates a queue whose thread runs on <paramref name="clock"/>.</summary>
    /// <param name="clock">The clock.</param>
    /// <param name="logger">Where to log; null for nowhere.</param>
    /// <exception cref="ArgumentNullException"><paramref name="clock"/> is null.</exception>
    public SimpleAgvInterface(DriveClock clock, ILogger? logger = null)
    {
        ArgumentNullException.ThrowIfNull(clock);
        Clock = clock;
        _logger = GuardedLogger.Guard(logger);
        _wake = clock.CreateSignal();
        _idle = clock.CreateSignal();
        _idle.Set();
        _exited = clock.CreateSignal();
        _worker = clock.StartThread("SimpleAgvInterface.Queue", WorkerMain);
    }

    /// <summary>Raised on the queue's thread when a row or an action starts or ends.</summary>
    public event EventHandler<QueueEvent>? Changed;

    /// <summary>The clock the queue runs on.</summary>
    public DriveClock Clock { get; }

    /// <summary>Every row queued so far, in order (a copy of the list; the rows are live views).</summary>
    public IReadOnlyList<QueueRowInfo> queueInfo
    {
        get
        {
            lock (_lock)
            {
                return _rows.ToArray();
            }
        }
    }

    /// <summary>Where the queue is as a whole: idle, running, paused or halted after a safety stop.</summary>
    public QueueState State
    {
        get
        {
            lock (_lock)
            {
                if (_haltedBy is not null)
                {
                    return QueueState.Halted;
                }

                bool pending = _rows.Exists(r => r.State is QueueItemState.Waiting or QueueItemState.Running);
                return !pending ? QueueState.Idle : _paused && !_rows.Exists(r => r.State == QueueItemState.Running) ? QueueState.Paused : QueueState.Running;
            }
        }
    }

    /// <summary>The row whose safety stop halted the queue (its <see cref="QueueRowInfo.SafetyStop"/> says why), or null.</summary>
    public QueueRowInfo? HaltedBy
    {
        get
        {
            lock (_lock)
            {
                return _haltedBy;
            }
        }
    }

    /// <summary>Whether the queue is paused.</summary>
    public bool IsPaused
    {
        get
        {
            lock (_lock)
            {
                return _paused;
            }
        }
    }

    /// <summary>Whether no row is waiting or running.</summary>
    public bool IsIdle => _idle.IsSet;

    /// <summary>Appends a row of actions; returns at once.</summary>
    /// <param name="actions">The row's actions, run in order.</param>
    /// <returns>The row's index in <see cref="queueInfo"/>.</returns>
    /// <exception cref="ArgumentException">No actions, or a null action.</exception>
    /// <exception cref="ObjectDisposedException">The queue was disposed.</exception>
    public int Queue(params QueueAction[] actions) => Queue(null, actions);

    /// <summary>Appends a row of plain actions (for example <c>() => DriveTask.WaitDriveTask(...)</c>); returns at once.</summary>
    /// <param name="actions">The row's actions, run in order.</param>
    /// <returns>The row's index in <see cref="queueInfo"/>.</returns>
    public int Queue(params Action[] actions) => Queue(null, actions);

    /// <summary>Appends a row of asynchronous actions (each awaited in turn, its token cancelled by <see cref="Stop"/>); returns at once.</summary>
    /// <param name="actions">The row's actions, run in order.</param>
    /// <returns>The row's index in <see cref="queueInfo"/>.</returns>
    /// <exception cref="ArgumentException">No actions, or a null action.</exception>
    /// <exception cref="ObjectDisposedException">The queue was disposed.</exception>
    public int Queue(params Func<CancellationToken, Task>[] actions) => Queue(null, actions);

    /// <summary>Appends a named row of asynchronous actions; returns at once.</summary>
    /// <param name="name">The row's name; null for "row N".</param>
    /// <param name="actions">The row's actions, run in order.</param>
    /// <returns>The row's index in <see cref="queueInfo"/>.</returns>
    /// <exception cref="ArgumentException">No actions, or a null action.</exception>
    /// <exception cref="ObjectDisposedException">The queue was disposed.</exception>
    public int Queue(string? name, params Func<CancellationToken, Task>[] actions)
    {
        ArgumentNullException.ThrowIfNull(actions);
        return Queue(name, actions.Select((a, i) => a is null ? null! : new QueueAction($"action {i + 1}", a)).ToArray());
    }

    /// <summary>Appends a named row of plain actions; returns at once.</summary>
    /// <param name="name">The row's name; null for "row N".</param>
    /// <param name="actions">The row's actions.</param>
    /// <returns>The row's index.</returns>
    public int Queue(string? name, params Action[] actions)
    {
        ArgumentNullException.ThrowIfNull(actions);
        return Queue(name, actions.Select((a, i) => a is null ? null! : new QueueAction($"action {i + 1}", a)).ToArray());
    }

    /// <summary>Appends a named row; returns at once.</summary>
    /// <param name="name">The row's name; null for "row N".</param>
    /// <param name="actions">The row's actions, run in order.</param>
    /// <returns>The row's index in <see cref="queueInfo"/>.</returns>
    /// <exception cref="ArgumentException">No actions, or a null action.</exception>
    /// <exception cref="ObjectDisposedException">The queue was disposed.</exception>
    public int Queue(string? name, params QueueAction[] actions)
    {
        ArgumentNullException.ThrowIfNull(actions);
        if (actions.Length == 0)
        {
            throw new ArgumentException("A queue row needs at least one action.", nameof(actions));
        }

        for (int i = 0; i < actions.Length; i++)
        {
            if (actions[i] is null || actions[i].Run is null)
            {
                throw new ArgumentException($"Action {i} of the row is null.", nameof(actions));
            }
        }

        int index;
        lock (_lock)
        {
            ObjectDisposedException.ThrowIf(_disposed, this);
            index = _rows.Count;
            _rows.Add(new QueueRowInfo(index, name ?? $"row {index}", actions.ToArray()));
            _idle.Reset();
        }

        _wake.Set();
        return index;
    }

    /// <summary>Holds the queue before its next row; the running row goes on.</summary>
    public void Pause()
    {
        lock (_lock)
        {
            _paused = true;
        }
    }

    /// <summary>
    /// Lets a paused queue go on, and a queue halted by a safety stop: the program has decided the
    /// vehicle may move again. Waiting rows then run in order.
    /// </summary>
    public void Resume()
    {
        lock (_lock)
        {
            _paused = false;
            _haltedBy = null;
            if (_next < _rows.Count)
            {
                _idle.Reset();
            }
        }

        _wake.Set();
    }

    /// <summary>
    /// Stops the running DriveTask (drives zeroed), fails the running row and marks every waiting row
    /// skipped. Returns at once; <see cref="WaitIdle"/> waits for the running action to give up.
    /// </summary>
    /// <param name="reason">Why, recorded in the rows and the stop.</param>
    /// <returns>How many waiting rows were skipped.</returns>
    public int Stop(string reason = "the queue was stopped")
    {
        ArgumentNullException.ThrowIfNull(reason);
        DriveTask? running;
        CancellationTokenSource? actionCts;
        int skipped = 0;
        List<QueueRowInfo> skippedRows = [];
        long now = Clock.Timestamp;
        lock (_lock)
        {
            _stopReason = reason;
            _abortRow = true;
            running = _runningTask;
            actionCts = _actionCts;
            foreach (QueueRowInfo row in _rows)
            {
                if (row.Skip(reason, now))
                {
                    skipped++;
                    skippedRows.Add(row);
                }
            }
        }

        running?.StopCore(StopReason.StopRequested, reason); // drives zeroed first
        CancelAction(actionCts);
        QueueLog.Stopped(_logger, reason, skipped);
        foreach (QueueRowInfo row in skippedRows)
        {
            Raise(row, -1, QueueItemState.Skipped);
        }

        _wake.Set();
        return skipped;
    }

    /// <summary>
    /// Blocks until no row is running and none will start by itself: every row has ended, or the queue
    /// halted after a safety stop (see <see cref="State"/>). On a paused queue with waiting rows: until
    /// resumed and done.
    /// </summary>
    /// <exception cref="InvalidOperationException">
    /// Called from the queue's own thread (inside an action or a <see cref="Changed"/> handler) or from a
    /// DriveTask an action started: the queue would wait for itself forever.
    /// </exception>
    public void WaitIdle()
    {
        ThrowIfOwnWork(nameof(WaitIdle));
        Clock.Wait(_idle);
    }

    /// <summary>
    /// Waits without blocking a thread until the queue is idle as <see cref="WaitIdle"/> means it: no row
    /// is running and none will start by itself. The task completes off the queue's thread.
    /// </summary>
    /// <param name="cancellationToken">Abandons the wait (the task is cancelled); it stops nothing on the queue.</param>
    /// <returns>A task that completes when the queue is idle (at once if it is idle now).</returns>
    /// <exception cref="InvalidOperationException">
    /// Called from the queue's own work (an action, its asynchronous flow, a <see cref="Changed"/>
    /// handler, or a DriveTask an action started): the action would wait for itself forever.
    /// </exception>
    public Task WaitIdleAsync(CancellationToken cancellationToken = default)
    {
        ThrowIfOwnWork(nameof(WaitIdleAsync));
        if (cancellationToken.IsCancellationRequested)
        {
            return Task.FromCanceled(cancellationToken);
        }

        Task waiter;
        lock (_lock)
        {
            if (_idle.IsSet)
            {
                return Task.CompletedTask;
            }

            _idleWaiters ??= new TaskCompletionSource(TaskCreationOptions.RunContinuationsAsynchronously);
            waiter = _idleWaiters.Task;
        }

        return waiter.WaitAsync(cancellationToken);
    }

    /// <summary>Stops the queue (as <see cref="Stop"/>) and ends its thread.</summary>
    /// <exception cref="InvalidOperationException">Called from a DriveTask an action started (it would wait for itself).</exception>
    public void Dispose()
    {
        lock (_lock)
        {
            if (_disposed)
            {
                return;
            }
        }

        if (!ReferenceEquals(Thread.CurrentThread, _worker))
        {
            ThrowIfOwnWork(nameof(Dispose));
        }

        Stop("the queue was disposed");
        lock (_lock)
        {
            _disposed = true;
        }

        _wake.Set();
        if (!ReferenceEquals(Thread.CurrentThread, _worker))
        {
            Clock.Wait(_exited);
            _worker.Join();
        }
    }

    private void WorkerMain()
    {
        DriveTask.t_startObserver = OnTaskStarted;
        try
        {
            while (true)
            {
                _wake.Reset();
                QueueRowInfo? row = null;
                lock (_lock)
                {
                    if (_disposed)
                    {
                        break;
                    }

                    while (!_paused && _haltedBy is null && _next < _rows.Count && row is null)
                    {
                        QueueRowInfo candidate = _rows[_next++];
                        if (candidate.State == QueueItemState.Waiting)
                        {
                            // Marked running under the queue's lock, so a concurrent Stop() cannot
                            // report it skipped after it was picked.
                            candidate.Start(Clock.Timestamp);
                            row = candidate;
                            _abortRow = false;
                        }
                    }

                    if (row is null && (_next >= _rows.Count || _haltedBy is not null))
                    {
                        SetIdleUnderLock(); // nothing will start by itself
                    }
                }

                if (row is null)
                {
                    Clock.Wait(_wake);
                    continue;
                }

                RunRow(row);
            }
        }
        finally
        {
            DriveTask.t_startObserver = null;
            lock (_lock)
            {
                SetIdleUnderLock();
            }

            _exited.Set();
        }
    }

    /// <summary>Sets the idle signal and completes the asynchronous waiters. Under <see cref="_lock"/>.</summary>
    private void SetIdleUnderLock()
    {
        // Completed first, so whoever WaitIdle() releases finds it completed too; its continuations
        // run asynchronously, never under this lock.
        _idleWaiters?.TrySetResult();
        _idleWaiters = null;
        _idle.Set();
    }

    private void RunRow(QueueRowInfo row)
    {
        Raise(row, -1, QueueItemState.Running);
        for (int i = 0; i < row.Actions.Count; i++)
        {
            string? abortReason;
            lock (_lock)
            {
                abortReason = _abortRow ? _stopReason : null;
                _runningTask = null;
                _actionTasks.Clear();
            }

            row.StartAction(i);
            Raise(row, i, QueueItemState.Running);
            Exception? error = abortReason is null ? null : new OperationCanceledException($"Row '{row.Name}' was stopped before action {i} ('{row.Actions[i].Name}'): {abortReason}.");
            if (error is null)
            {
                QueueAction action = row.Actions[i];
                if (action.RunAsync is { } runAsync)
                {
                    error = RunAsyncAction(row, i, runAsync);
                }
                else
                {
                    try
                    {
                        action.Run();
                    }
                    catch (Exception ex)
                    {
                        error = ex;
                    }
                }
            }

            DriveTask? task;
            DriveTask[] started;
            lock (_lock)
            {
                task = _runningTask;
                _runningTask = null;
                started = [.. _actionTasks];
                _actionTasks.Clear();
            }

            if (SafetyStopOf(started, error) is { } safety)
            {
                error ??= safety.Error; // the action caught it: the row fails all the same
                row.MarkSafetyStop(safety.Reason, safety.Timestamp);
                lock (_lock)
                {
                    _haltedBy = row;
                }
            }

            int? stoppedReason = task is { IsCompleted: true } ? task.stopped_reason : null;
            row.EndAction(i, error, stoppedReason);
            Raise(row, i, error is null ? QueueItemState.Done : QueueItemState.Failed);
            if (error is not null)
            {
                QueueLog.ActionFailed(_logger, row.Index, row.Name, i, row.Actions[i].Name, error);
                break;
            }
        }

        row.End(Clock.Timestamp);
        if (row.SafetyStop is { } why)
        {
            QueueLog.Halted(_logger, row.Index, row.Name, why);
        }

        Raise(row, -1, row.State);
    }

    /// <summary>
    /// The safety stop among the DriveTasks an action started, or in the exception it threw: a stop
    /// by the watchdog or <c>DriveStop</c>, or one whose drives failed to zero.
    /// </summary>
    private (StopReason Reason, long Timestamp, Exception Error)? SafetyStopOf(DriveTask[] started, Exception? error)
    {
        if (error is DriveStoppedException stopped && IsSafetyStop(stopped.Reason, stopped.ZeroingFailure))
        {
            DriveTask? own = Array.Find(started, t => t.Name == stopped.TaskName);
            return (stopped.Reason, own?.StopTimestamp ?? Clock.Timestamp, stopped);
        }

        foreach (DriveTask t in started)
        {
            StopReason reason = t.StopReason;
            AggregateException? zeroing = t.ZeroingFailure;
            if (IsSafetyStop(reason, zeroing))
            {
                return (reason, t.StopTimestamp, new DriveStoppedException(t.Name, reason, t.StopDetail, null, zeroing));
            }
        }

        return null;
    }

    /// <summary>
    /// Runs an asynchronous action on the queue's thread: starts it with a token <see cref="Stop"/>
    /// cancels, runs the continuations posted back to this thread until its task completes, and
    /// returns what failed it (null when it ran to completion).
    /// </summary>
    private Exception? RunAsyncAction(QueueRowInfo row, int index, Func<CancellationToken, Task> runAsync)
    {
        var cts = new CancellationTokenSource();
        Action<DriveTask>? observer = null;
        observer = task => OnFlowTaskStarted(observer!, task);
        lock (_lock)
        {
            if (_abortRow)
            {
                cts.Cancel(); // Stop() came after the row's abort check: the action starts cancelled
            }

            _actionCts = cts;
            _flowObserver = observer;
        }

        var pump = new QueuePump(Clock);
        SynchronizationContext? previousContext = SynchronizationContext.Current;
        Action<DriveTask>? previousFlow = DriveTask.FlowStartObserver;
        Exception? error = null;
        try
        {
            SynchronizationContext.SetSynchronizationContext(pump);
            Task? task = null;
            DriveTask.FlowStartObserver = observer; // flows into every continuation of the action
            try
            {
                task = runAsync(cts.Token)
                    ?? throw new InvalidOperationException($"Action {index} ('{row.Actions[index].Name}') of row '{row.Name}' returned a null task.");
            }
            catch (Exception ex)
            {
                error = ex;
            }
            finally
            {
                DriveTask.FlowStartObserver = previousFlow;
            }

            if (task is not null)
            {
                pump.RunUntilCompleted(task);
                try
                {
                    task.GetAwaiter().GetResult(); // the first exception, as await gives it; cancellation as OperationCanceledException
                }
                catch (Exception ex)
                {
                    error = ex;
                }

                error ??= pump.CallbackFailure;
            }
        }
        finally
        {
            SynchronizationContext.SetSynchronizationContext(previousContext);
            pump.Close(); // whatever is posted from now on runs on the thread pool
            lock (_lock)
            {
                _actionCts = null;
                _flowObserver = null;
            }

            cts.Dispose();
        }

        return error;
    }

    /// <summary>Cancels an asynchronous action's token, outside the lock; it may have ended meanwhile.</summary>
    private static void CancelAction(CancellationTokenSource? cts)
    {
        if (cts is null)
        {
            return;
        }

        try
        {
            cts.Cancel();
        }
        catch (ObjectDisposedException)
        {
            // The action ended (and its source was disposed) between the read and the cancel.
        }
    }

    private static bool IsSafetyStop(StopReason reason, AggregateException? zeroing) =>
        reason is StopReason.Watchdog or StopReason.DriveStop || zeroing is not null;

    /// <summary>Refuses a blocking call from the queue's own work, which it would wait for.</summary>
    private void ThrowIfOwnWork(string what)
    {
        bool own = ReferenceEquals(Thread.CurrentThread, _worker);
        Action<DriveTask>? flow = DriveTask.FlowStartObserver;
        if (!own && (DriveTask.Current is not null || flow is not null))
        {
            DriveTask? current = DriveTask.Current;
            lock (_lock)
            {
                own = (current is not null && _actionTasks.Contains(current)) || (flow is not null && ReferenceEquals(flow, _flowObserver));
            }
        }

        if (own)
        {
            throw new InvalidOperationException(
                $"SimpleAgvInterface.{what}() was called from the queue's own work (an action or its asynchronous flow, a Changed handler, or a DriveTask an action started), which would wait for itself forever. Queue the work instead, or wait from another thread.");
        }
    }

    /// <summary>Called on the worker thread when an action starts a DriveTask.</summary>
    private void OnTaskStarted(DriveTask task)
    {
        bool abort;
        string reason;
        lock (_lock)
        {
            _runningTask = task;
            _actionTasks.Add(task);
            abort = _abortRow;
            reason = _stopReason;
        }

        if (abort)
        {
            task.StopCore(StopReason.StopRequested, reason);
        }
    }

    /// <summary>
    /// Called on whatever thread an asynchronous action's flow started a DriveTask on (other than the
    /// queue's own, which <see cref="OnTaskStarted"/> covers): counted as the running action's task
    /// while that action still runs.
    /// </summary>
    private void OnFlowTaskStarted(Action<DriveTask> observer, DriveTask task)
    {
        bool abort;
        string reason;
        lock (_lock)
        {
            if (!ReferenceEquals(_flowObserver, observer))
            {
                return; // a leftover of an action that has ended
            }

            _runningTask = task;
            _actionTasks.Add(task);
            abort = _abortRow;
            reason = _stopReason;
        }

        if (abort)
        {
            task.StopCore(StopReason.StopRequested, reason);
        }
    }

    private void Raise(QueueRowInfo row, int action, QueueItemState state)
    {
        EventHandler<QueueEvent>? handler = Changed;
        if (handler is null)
        {
            return;
        }

        try
        {
            handler(this, new QueueEvent(row, action, state, Clock.Timestamp));
        }
        catch (Exception ex)
        {
            QueueLog.HandlerFailed(_logger, ex);
        }
    }
}

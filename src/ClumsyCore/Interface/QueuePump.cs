using System.Collections.Concurrent;

namespace ClumsyCore;

/// <summary>
/// The synchronization context of the queue's thread while an asynchronous action runs: what the
/// action posts back (the continuations of its awaits) is run on the queue's thread, one at a time,
/// in the order posted. The thread waits for posts on the queue's clock, so on a virtual clock time
/// moves while the action awaits, and the continuations run in a fixed order.
/// </summary>
/// <remarks>
/// <see cref="Post"/> may be called from any thread. Once <see cref="Close"/> has been called (the
/// action has ended), posts go to the thread pool instead, so nothing posted is ever lost.
/// </remarks>
internal sealed class QueuePump : SynchronizationContext
{
    /// <summary>The posted callbacks, in order.</summary>
    private readonly ConcurrentQueue<(SendOrPostCallback Callback, object? State)> _work = new();

    /// <summary>Set when a callback is posted or the action's task completes.</summary>
    private readonly ClockSignal _posted;

    /// <summary>The clock the queue's thread waits on.</summary>
    private readonly DriveClock _clock;

    /// <summary>Whether the pump has stopped running callbacks.</summary>
    private volatile bool _closed;

    /// <summary>The first exception a posted callback threw, if any.</summary>
    private Exception? _callbackFailure;

    public QueuePump(DriveClock clock)
    {
        _clock = clock;
        _posted = clock.CreateSignal();
    }

    /// <summary>The first exception a posted callback (not the action's own continuation) threw, or null.</summary>
    public Exception? CallbackFailure => Volatile.Read(ref _callbackFailure);

    /// <inheritdoc/>
    public override void Post(SendOrPostCallback d, object? state)
    {
        ArgumentNullException.ThrowIfNull(d);
        _work.Enqueue((d, state));
        if (_closed)
        {
            DrainToThreadPool(); // closed meanwhile: the pump will not see it
            return;
        }

        _posted.Set();
    }

    /// <inheritdoc/>
    public override SynchronizationContext CreateCopy() => this;

    /// <summary>Runs posted callbacks on the calling thread until <paramref name="task"/> has completed.</summary>
    public void RunUntilCompleted(Task task)
    {
        task.ConfigureAwait(false).GetAwaiter().UnsafeOnCompleted(_posted.Set);
        while (true)
        {
            _posted.Reset();
            while (_work.TryDequeue(out (SendOrPostCallback Callback, object? State) item))
            {
                try
                {
                    item.Callback(item.State);
                }
                catch (Exception ex)
                {
                    Interlocked.CompareExchange(ref _callbackFailure, ex, null);
                }
            }

            if (task.IsCompleted)
            {
                return;
            }

            _clock.Wait(_posted);
        }
    }

    /// <summary>Stops running callbacks here: what is left, and what comes later, goes to the thread pool.</summary>
    public void Close()
    {
        _closed = true;
        DrainToThreadPool();
    }

    private void DrainToThreadPool()
    {
        while (_work.TryDequeue(out (SendOrPostCallback Callback, object? State) item))
        {
            ThreadPool.QueueUserWorkItem(static s => s.Callback(s.State), item, preferLocal: false);
        }
    }
}

namespace ClumsyCore;

/// <summary>
/// Runs one <see cref="DriveWork"/> on a thread of its own — the seed's model, a thread per
/// movement and one for its conditions: sleeps (and spins the work's <see cref="DriveWork.SpinNs"/>)
/// to each deadline the work returns, replans when woken, and ends when the work has finished.
/// </summary>
/// <remarks>
/// <see cref="Add"/> once, from any thread; <see cref="Wake"/> from any thread (the executor's own
/// included: a stop decided by its own work); <see cref="Join"/> from any thread but the executor's. On a <see cref="VirtualClock"/> the thread takes part in the clock from
/// <see cref="Add"/> on, so the clock cannot pass the work's first deadline before the thread runs.
/// </remarks>
internal sealed class DedicatedExecutor : WorkExecutor
{
    /// <summary>The stack each executor thread gets.</summary>
    private const int StackSize = 1024 * 1024;

    /// <summary>The clock the work runs on.</summary>
    private readonly DriveClock _clock;

    /// <summary>The thread's name.</summary>
    private readonly string _name;

    /// <summary>The priority the thread asks for.</summary>
    private readonly DriveThreadPriority _asked;

    /// <summary>Wakes the thread out of turn.</summary>
    private readonly ClockSignal _wake;

    /// <summary>The work, once added.</summary>
    private DriveWork? _work;

    /// <summary>The thread, once started.</summary>
    private Thread? _thread;

    /// <summary>The thread's membership of a virtual clock.</summary>
    private ClockParticipant? _participant;

    /// <summary>Creates an executor; its thread starts with <see cref="Add"/>.</summary>
    /// <param name="clock">The task's clock.</param>
    /// <param name="name">The thread's name.</param>
    /// <param name="asked">The priority the thread asks for (not on a virtual clock).</param>
    public DedicatedExecutor(DriveClock clock, string name, DriveThreadPriority asked)
    {
        _clock = clock;
        _name = name;
        _asked = asked;
        _wake = clock.CreateSignal();
    }

    /// <inheritdoc/>
    public override bool IsShared => false;

    /// <inheritdoc/>
    public override bool IsCurrentThread => ReferenceEquals(Thread.CurrentThread, Volatile.Read(ref _thread));

    /// <inheritdoc/>
    public override void Add(DriveWork work)
    {
        if (_work is not null)
        {
            throw new InvalidOperationException($"The executor '{_name}' already runs a work.");
        }

        _work = work;
        _participant = _clock.AddParticipant(_name);
        try
        {
            var thread = new Thread(Main, StackSize) { IsBackground = true, Name = _name };
            Volatile.Write(ref _thread, thread);
            thread.Start();
        }
        catch
        {
            // Nothing ran: leave no participant or thread behind.
            _participant?.Leave();
            _participant = null;
            Volatile.Write(ref _thread, null);
            _work = null;
            throw;
        }
    }

    /// <inheritdoc/>
    public override void Wake(DriveWork work) => _wake.Set();

    /// <inheritdoc/>
    public override void Join() => Volatile.Read(ref _thread)?.Join();

    private void Main()
    {
        DriveWork work = _work!;
        _participant?.Attach();
        EnterThread();
        try
        {
            Granted = _clock.IsVirtual ? GrantedPriority.Virtual : ThreadTuning.Apply(_asked);
            RunToEnd(work);
        }
        catch (Exception ex)
        {
            work.Abort(ex);
        }
        finally
        {
            ThreadTuning.Release(Granted);
            LeaveThread();
            _participant?.Leave();
        }
    }

    /// <summary>Replans, waits for the deadline (or a wake), runs; until the work has finished.</summary>
    private void RunToEnd(DriveWork work)
    {
        // Reset before replanning: a wake after the reset is seen by the next wait, and one before it
        // changed nothing that this replan does not read.
        _wake.Reset();
        long deadline = work.Replan();
        while (deadline != DriveWork.Finished)
        {
            bool woken;
            if (deadline == DriveWork.Idle)
            {
                _clock.Wait(_wake);
                woken = true;
            }
            else
            {
                woken = _clock.WaitUntilSpinning(deadline, _wake, work.SpinNs, out long overshootNs);
                if (!woken && overshootNs >= 0)
                {
                    work.ObserveWake(overshootNs);
                }
            }

            if (woken)
            {
                _wake.Reset();
                deadline = work.Replan();
            }
            else
            {
                long now = _clock.Timestamp;
                deadline = work.Run(ref now);
            }
        }
    }
}

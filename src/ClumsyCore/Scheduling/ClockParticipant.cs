namespace ClumsyCore;

/// <summary>A thread's membership of a clock, registered before the thread starts.</summary>
internal abstract class ClockParticipant
{
    /// <summary>Called first on the participating thread; returns when the thread may run.</summary>
    public abstract void Attach();

    /// <summary>Called last on the participating thread (or by the creator if the thread never started).</summary>
    public abstract void Leave();
}

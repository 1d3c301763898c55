using ClumsyCore;

namespace Clumsy.Sim.Missions;

/// <summary>
/// Watches a mission run live (a dashboard, a test): told when the rows are queued and when the run is
/// over, and given a <see cref="MissionRunView"/> to read the vehicle, the queue and the plan from.
/// Set it in <see cref="MissionRunOptions.Observer"/>.
/// </summary>
/// <remarks>
/// <para><b>Threads.</b> Both calls come on the thread of <see cref="MissionRunner.Run()"/>, which on a
/// virtual clock takes part in it: while an observer's call runs, virtual time stands still. A call
/// must return promptly; it may start a thread of the clock (<see cref="DriveClock.StartThread"/>) to
/// pace virtual time, which must end by <see cref="Ended"/>. An exception from an observer ends the run
/// as any other failure of the runner does.</para>
/// <para>The observer must not drive the vehicle itself; it may act on it the way a program would:
/// <see cref="SimpleAgvInterface.Pause"/>, <see cref="SimpleAgvInterface.Resume"/>,
/// <see cref="SimpleAgvInterface.Stop"/>, <see cref="PilotBase.DriveStop"/>, from any thread.</para>
/// </remarks>
public abstract class MissionObserver
{
    /// <summary>The rows are queued and the run has begun (the first row may already be running).</summary>
    /// <param name="run">The run.</param>
    public virtual void Started(MissionRunView run)
    {
    }

    /// <summary>
    /// The run is over: every row has ended (or the run was stopped, or failed); called once for every
    /// <see cref="Started"/>, also when the run throws. The queue is disposed by now; the vehicle is
    /// not yet.
    /// </summary>
    /// <param name="run">The run.</param>
    public virtual void Ended(MissionRunView run)
    {
    }
}
